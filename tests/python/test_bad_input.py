"""Bad input raises a Python exception with the app's message, in-process, and leaves the
environment usable: never a crash."""

import numpy as np
import pytest

import hrc_twin


def key_range(key):
    """The accepted values of `key` as the config's key table (hrc_eval --list-keys) states."""
    for name, accepted, _ in hrc_twin.make_config().keys():
        if name == key:
            return accepted
    raise AssertionError(f"no key {key}")


def test_exception_classes():
    for cls in (hrc_twin.ConfigError, hrc_twin.CellError, hrc_twin.ModelError,
                hrc_twin.CheckpointError, hrc_twin.PolicyNameError):
        assert issubclass(cls, ValueError), cls
    assert issubclass(hrc_twin.RenderError, RuntimeError)
    assert issubclass(hrc_twin.IoError, OSError)


def test_out_of_range_value_names_the_key_and_range():
    accepted = key_range("ssm.v_human")
    assert "[0, 5]" in accepted
    with pytest.raises(hrc_twin.ConfigError) as err:
        hrc_twin.Env(overrides={"ssm.v_human": -3})
    message = str(err.value)
    assert "ssm.v_human" in message and "[0, 5]" in message and "-3" in message
    # the same through make_config, Config.with_overrides and the string form
    with pytest.raises(hrc_twin.ConfigError, match=r"ssm\.v_human.*\[0, 5\]"):
        hrc_twin.make_config(overrides="ssm.v_human=9")
    with pytest.raises(hrc_twin.ConfigError, match=r"ssm\.v_human.*\[0, 5\]"):
        hrc_twin.make_config().with_overrides(["ssm.v_human=9"])
    with pytest.raises(hrc_twin.ConfigError, match=r"env\.physics.*dynamic \| kinematic"):
        hrc_twin.Env(physics="quantum")


def test_unknown_key_and_malformed_override():
    with pytest.raises(hrc_twin.ConfigError, match=r"unknown key 'ssm\.nope'"):
        hrc_twin.Env(overrides={"ssm.nope": 1})
    with pytest.raises(hrc_twin.ConfigError, match="key.path=value"):
        hrc_twin.Env(overrides=["garbage"])


def test_missing_config_file(tmp_path):
    path = tmp_path / "missing.yaml"
    with pytest.raises(hrc_twin.ConfigError) as err:
        hrc_twin.Env(path)
    assert str(path) in str(err.value) and "cannot read config file" in str(err.value)


def test_config_file_with_a_bad_value_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("ssm:\n  v_human: -3\n")
    with pytest.raises(hrc_twin.ConfigError, match=r"bad\.yaml: key 'ssm\.v_human'.*\[0, 5\]"):
        hrc_twin.Env(path)
    path.write_text("ssm: [\n")
    with pytest.raises(hrc_twin.ConfigError, match=r"bad\.yaml: malformed YAML"):
        hrc_twin.make_config(path)


def test_bad_cell_path():
    with pytest.raises(ValueError) as err:
        hrc_twin.Env(cell="nope.yaml")
    assert isinstance(err.value, (hrc_twin.ConfigError, hrc_twin.CellError)), type(err.value)
    assert "nope.yaml" in str(err.value)


def test_cell_file_that_is_no_cell(tmp_path):
    path = tmp_path / "not_a_cell.yaml"
    path.write_text("ssm:\n  v_human: 1\n")
    with pytest.raises(hrc_twin.CellError, match=r"not_a_cell\.yaml.*unknown key 'ssm'"):
        hrc_twin.Env(cell=str(path))


def test_bad_render_mode():
    with pytest.raises(ValueError, match="render_mode"):
        hrc_twin.Env(render_mode="human")


@pytest.fixture
def env(config):
    return hrc_twin.Env(config)


def test_step_before_reset(env):
    with pytest.raises(RuntimeError, match="reset"):
        env.step(8)
    obs, info = env.reset(seed=1)
    env.step(int(np.flatnonzero(info["action_mask"])[0]))


def test_invalid_action_leaves_the_env_usable(config, env):
    greedy = hrc_twin.load_policy("greedy", config)
    obs, info = env.reset(seed=3)
    mask = info["action_mask"]
    invalid = int(np.flatnonzero(~mask)[0])
    with pytest.raises(ValueError, match=rf"action {invalid} .*not valid"):
        env.step(invalid)
    for bad in (-1, env.num_actions, 100):
        with pytest.raises(ValueError, match=rf"action {bad} outside \[0, {env.num_actions - 1}\]"):
            env.step(bad)
    assert np.array_equal(env.observe(), obs) and env.sim_time_s == 0.0
    # the episode goes on exactly as a fresh one of the same seed
    fresh = hrc_twin.Env(config)
    fresh.reset(seed=3)
    for _ in range(20):
        a = greedy.act(env)
        assert a == greedy.act(fresh)
        x, y = env.step(a), fresh.step(a)
        assert np.array_equal(x[0], y[0]) and x[1] == y[1]


@pytest.mark.parametrize("action", [1.5, 0.0, "0", None, True, [0], np.array([0]), 2**40,
                                    -2**40])
def test_non_integer_or_huge_action_raises_value_error(env, action):
    obs, _ = env.reset(seed=4)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    assert np.array_equal(env.observe(), obs)
    # numpy integers are accepted
    mask = env.action_masks()
    env.step(np.int64(np.flatnonzero(mask)[0]))


def test_step_after_the_end(config, env):
    greedy = hrc_twin.load_policy("greedy", config)
    env.reset(seed=5)
    while True:
        _, _, terminated, truncated, info = env.step(greedy.act(env))
        if terminated or truncated:
            break
    assert env.done
    with pytest.raises(RuntimeError, match="ended"):
        env.step(8)
    with pytest.raises(RuntimeError, match="ended"):
        greedy.act(env)
    assert env.episode() == info["episode"]  # unchanged by the refused calls
    obs, info = env.reset(seed=5)
    assert not env.done
    env.step(greedy.act(env))


def test_reset_options_are_refused(env):
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"x": 1})
    obs, info = env.reset(options={})  # empty options are fine
    assert info["seed"] == 0


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "3"])
def test_bad_seed_raises_value_error(env, seed):
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    obs, info = env.reset(seed=2**64 - 1)  # the largest seed is fine
    assert info["seed"] == 2**64 - 1


def test_learned_policy_refuses_bad_shapes(proactive_run, config, env):
    policy = hrc_twin.load_policy(proactive_run, config)
    obs, info = env.reset(seed=1)
    with pytest.raises(ValueError, match="mask"):
        policy(obs, np.zeros(env.num_actions, dtype=bool))
    with pytest.raises(ValueError, match="evaluate"):
        policy.evaluate(obs[:-1], info["action_mask"])
    with pytest.raises(ValueError, match="mask"):
        policy.evaluate(obs, np.zeros(env.num_actions, dtype=bool))
    assert info["action_mask"][policy(obs, info["action_mask"])]


def test_unknown_camera_raises_render_error(config):
    env = hrc_twin.Env(config, overrides={"render.camera": "nope"})
    env.reset(seed=1)
    with pytest.raises(hrc_twin.RenderError, match="camera 'nope'.*overview"):
        env.render()
    env.step(int(np.flatnonzero(env.action_masks())[0]))  # the environment still steps
