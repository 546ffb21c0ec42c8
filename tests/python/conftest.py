"""Fixtures of the hrc_twin suite (tests/python/test_*.py).

The build directory comes from HRC_BINARY_DIR (ctest sets it; default <repo>/build): its python/
folder holds the package hrc_twin (the extension hrc_twin._core beside the copied .py files) and
its hrc_eval is the reference the Python episodes are compared with. Every path is absolute, so the
suite runs from any working directory:

    HRC_BINARY_DIR=/path/to/build /usr/bin/python3 -m pytest -q tests/python
"""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
BINARY_DIR = Path(os.environ.get("HRC_BINARY_DIR") or REPO_ROOT / "build").resolve()
PYTHON_DIR = BINARY_DIR / "python"

# openapi_test.py is a script run by its own ctest entry (openapi_examples), not a pytest module
collect_ignore = ["openapi_test.py"]

if not (PYTHON_DIR / "hrc_twin" / "__init__.py").is_file():
    raise pytest.UsageError(
        f"{PYTHON_DIR}/hrc_twin not found: build the module (cmake --build BUILD --target "
        f"hrc_twin_core) and set HRC_BINARY_DIR to that build directory (now {BINARY_DIR})")
sys.path.insert(0, str(PYTHON_DIR))

import hrc_twin  # noqa: E402  (after the path is set)

# the trained run every comparison uses: oracle perception, the default config
PROACTIVE_RUN = REPO_ROOT / "docs" / "runs" / "proactive"
# seeds of the comparisons with hrc_eval (episode i has seed + i, as hrc_eval --seed)
EVAL_SEED = 1000
EVAL_EPISODES = 3


def pytest_configure(config):
    # ctest gives every test a temporary folder below the build tree (TEST_TMPDIR)
    tmp = os.environ.get("TEST_TMPDIR")
    if tmp and not config.option.basetemp:
        config.option.basetemp = os.path.join(tmp, "python_module")


def _exe(name: str) -> Path:
    path = BINARY_DIR / name
    if not os.access(path, os.X_OK):
        pytest.fail(f"{path} is missing: build it (cmake --build {BINARY_DIR} --target {name})")
    return path


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def binary_dir() -> Path:
    return BINARY_DIR


@pytest.fixture(scope="session")
def hrc_eval() -> Path:
    """The path of the build's hrc_eval."""
    return _exe("hrc_eval")


@pytest.fixture(scope="session")
def proactive_run() -> Path:
    assert (PROACTIVE_RUN / "checkpoint.pt").is_file(), PROACTIVE_RUN
    return PROACTIVE_RUN


@pytest.fixture(scope="session")
def eval_csv(hrc_eval, tmp_path_factory):
    """eval_csv(policy, episodes, seed, *sets) -> the rows of `hrc_eval --csv` (dicts of text),
    one per episode in seed order; each distinct call runs hrc_eval once per session."""
    cache = {}

    def run(policy, episodes=EVAL_EPISODES, seed=EVAL_SEED, *sets):
        key = (str(policy), episodes, seed, sets)
        if key not in cache:
            out = tmp_path_factory.mktemp("hrc_eval")
            path = out / "episodes.csv"
            cmd = [str(hrc_eval), "--policy", str(policy), "--episodes", str(episodes), "--seed",
                   str(seed), "--threads", "2", "--csv", str(path)]
            for s in sets:
                cmd += ["--set", s]
            # run from an unrelated folder: nothing may depend on the working directory
            proc = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=300)
            assert proc.returncode == 0, f"{cmd} failed:\n{proc.stdout}\n{proc.stderr}"
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            assert [int(r["seed"]) for r in rows] == list(range(seed, seed + episodes)), rows
            cache[key] = rows
        return cache[key]

    return run


def assert_episode_matches_row(episode: dict, row: dict, where: str = ""):
    """An info["episode"] dict against one hrc_eval --csv row: the same columns, integers exact,
    floats equal to the 6 significant digits the CSV prints (ostream's default precision, the
    same text as %g) and within the matching relative tolerance."""
    columns = hrc_twin.episode_columns()
    assert list(row)[:3] == ["policy", "physics", "seed"], list(row)
    assert list(row)[3:] == columns, "hrc_eval's CSV columns differ from episode_columns()"
    assert int(row["seed"]) == episode["seed"], where
    for key in columns:
        value, text = episode[key], row[key]
        if isinstance(value, int):
            assert value == int(text), f"{where} {key}: python {value}, hrc_eval {text}"
        else:
            assert isinstance(value, float), (key, type(value))
            assert f"{value:g}" == text, f"{where} {key}: python {value!r}, hrc_eval {text}"
            assert math.isclose(value, float(text), rel_tol=5e-6), (key, value)


@pytest.fixture(scope="session")
def match_row():
    """The function assert_episode_matches_row(episode, row, where)."""
    return assert_episode_matches_row


@pytest.fixture(scope="session")
def config():
    """The default config (embedded defaults: kinematic physics, oracle perception)."""
    cfg = hrc_twin.make_config()
    assert cfg.physics == "kinematic" and cfg.perception == "oracle"
    return cfg
