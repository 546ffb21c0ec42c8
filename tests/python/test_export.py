"""A trained run's actor as PyTorch: hrc_twin.torch_policy and export_torch act as the C++
policy (and so as hrc_eval) does."""

import numpy as np
import pytest
import torch  # Debian's python3-torch

import hrc_twin
from conftest import EVAL_EPISODES, EVAL_SEED


@pytest.fixture(scope="module")
def module(proactive_run, config):
    return hrc_twin.torch_policy(proactive_run, config)


@pytest.fixture(scope="module")
def recorded(proactive_run, config):
    """Every observation and mask of EVAL_EPISODES episodes driven by the C++ policy, with the
    C++ policy's actions."""
    policy = hrc_twin.load_policy(proactive_run, config)
    env = hrc_twin.Env(config)
    obs_rows, mask_rows, actions = [], [], []
    for i in range(EVAL_EPISODES):
        obs, info = env.reset(seed=EVAL_SEED + i)
        while True:
            a = policy(obs, info["action_mask"])
            obs_rows.append(obs)
            mask_rows.append(info["action_mask"])
            actions.append(a)
            obs, _, terminated, truncated, info = env.step(a)
            if terminated or truncated:
                break
    return np.array(obs_rows), np.array(mask_rows), np.array(actions, dtype=np.int64)


def test_module_describes_the_network(module, config):
    assert isinstance(module, torch.nn.Module)
    assert not module.training
    assert module.obs_dim == config.obs_dim and module.num_actions == config.num_actions
    assert module.layout == "oracle"
    assert module.action_names == config.action_names
    logits = module.logits(torch.zeros(2, config.obs_dim))
    assert logits.shape == (2, config.num_actions) and logits.dtype == torch.float32


def test_torch_actions_equal_the_cpp_policy(module, recorded):
    obs, masks, actions = recorded
    assert len(actions) > 300  # three whole episodes
    with torch.no_grad():
        out = module(torch.from_numpy(obs), torch.from_numpy(masks))
    assert out.dtype == torch.int64 and out.shape == (len(actions),)
    mismatch = np.flatnonzero(out.numpy() != actions)
    assert mismatch.size == 0, f"{mismatch.size} of {len(actions)} decisions differ: {mismatch[:10]}"
    # and row by row, as an agent loop calls it
    with torch.no_grad():
        for t in range(0, len(actions), 37):
            a = module(torch.from_numpy(obs[t][None, :]), torch.from_numpy(masks[t][None, :]))
            assert int(a[0]) == actions[t]
    # the mask binds in the module too
    forbid = masks.copy()
    forbid[np.arange(len(actions)), actions] = False
    keep = forbid.any(axis=1)
    with torch.no_grad():
        other = module(torch.from_numpy(obs[keep]), torch.from_numpy(forbid[keep])).numpy()
    assert np.all(forbid[keep][np.arange(keep.sum()), other])


def test_episode_driven_by_torch_equals_hrc_eval(module, proactive_run, config, eval_csv,
                                                 match_row):
    rows = eval_csv(str(proactive_run), EVAL_EPISODES, EVAL_SEED)
    env = hrc_twin.Env(config)
    for i, row in enumerate(rows):
        obs, info = env.reset(seed=EVAL_SEED + i)
        with torch.no_grad():
            while True:
                a = module(torch.from_numpy(obs)[None, :],
                           torch.from_numpy(info["action_mask"])[None, :])
                obs, _, terminated, truncated, info = env.step(int(a[0]))
                if terminated or truncated:
                    break
        match_row(info["episode"], row, f"torch-driven seed {EVAL_SEED + i}")


def test_export_torch_script(proactive_run, config, recorded, tmp_path):
    path = tmp_path / "a.pt"
    out = hrc_twin.export_torch(proactive_run, path, config)
    assert out == str(path) and path.stat().st_size > 1000
    scripted = torch.jit.load(str(path))
    obs, masks, actions = recorded
    with torch.no_grad():
        got = scripted(torch.from_numpy(obs), torch.from_numpy(masks)).numpy()
    assert np.array_equal(got, actions)


def test_export_refuses_a_checkpoint_of_another_layout(repo_root, config, tmp_path):
    with pytest.raises(hrc_twin.CheckpointError, match="tracked"):
        hrc_twin.torch_policy(repo_root / "docs" / "runs" / "tracked", config)
    with pytest.raises(hrc_twin.CheckpointError):
        hrc_twin.export_torch(repo_root / "docs" / "runs" / "tracked", tmp_path / "b.pt", config)
    assert not (tmp_path / "b.pt").exists()
