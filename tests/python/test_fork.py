"""Env.snapshot / restore / fork and EnvState's bytes: the same state gives the same future, a
fork's future is the C++ fork's (_core.reference_episode with fork_after)."""

import copy

import numpy as np
import pytest

import hrc_twin

SEED = 1000
FORK_AFTER = 10


@pytest.fixture(scope="module")
def greedy(config):
    return hrc_twin.load_policy("greedy", config)


def advance(env, policy, k):
    """k greedy decisions from the current state."""
    for _ in range(k):
        _, _, terminated, truncated, _ = env.step(policy.act(env))
        assert not (terminated or truncated)


def future(env, policy, actions=None):
    """Runs the current episode of `env` to its end, greedy or replaying `actions`; returns the
    obs, masks before each decision, the actions, rewards and the final episode dict."""
    out = {"obs": [], "masks": [], "actions": [], "rewards": []}
    obs, mask = env.observe(), env.action_masks()
    t = 0
    while True:
        a = policy.act(env) if actions is None else int(actions[t])
        out["obs"].append(obs)
        out["masks"].append(mask)
        out["actions"].append(a)
        obs, reward, terminated, truncated, info = env.step(a)
        mask = info["action_mask"]
        out["rewards"].append(reward)
        t += 1
        if terminated or truncated:
            break
    result = {k: np.array(v) for k, v in out.items()}
    result["episode"] = info["episode"]
    result["last_obs"] = obs
    return result


def same(a, b, keys=("obs", "masks", "actions", "rewards", "last_obs")):
    return all(a[k].shape == b[k].shape and np.array_equal(a[k], b[k]) for k in keys)


def without_seed(episode):
    return {k: v for k, v in episode.items() if k != "seed"}


def test_restore_returns_to_the_same_future(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    advance(env, greedy, FORK_AFTER)
    state = env.snapshot()
    assert not state.done and state.time == env.sim_time_s > 0
    obs_at_snapshot = env.observe()
    first = future(env, greedy)
    assert env.done
    env.restore(state)
    assert not env.done and env.sim_time_s == state.time
    assert np.array_equal(env.observe(), obs_at_snapshot)
    again = future(env, greedy, first["actions"])
    assert same(first, again) and first["episode"] == again["episode"]
    # the state is a value: restoring it twice more (and a copy of it) still gives that future
    for s in (state, copy.copy(state), copy.deepcopy(state)):
        env.restore(s)
        assert same(first, future(env, greedy))


def test_restore_into_a_fresh_env(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    advance(env, greedy, FORK_AFTER)
    state = env.snapshot()
    first = future(env, greedy)
    other = hrc_twin.Env(config)
    other.restore(state)
    second = future(other, greedy)
    assert same(first, second)
    assert without_seed(first["episode"]) == without_seed(second["episode"])


def test_restore_and_fork_keep_the_episode_seed(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    advance(env, greedy, 3)
    state = env.snapshot()
    restored = hrc_twin.Env(config)
    restored.restore(state)
    forked = hrc_twin.Env(config)
    forked.fork(state, 5)
    assert future(restored, greedy)["episode"]["seed"] == SEED
    assert future(forked, greedy)["episode"]["seed"] == SEED


def test_fork_with_the_same_human_seed_gives_the_same_future(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    advance(env, greedy, FORK_AFTER)
    state = env.snapshot()
    futures = {}
    for s in (1, 1, 2, 3, 4):
        env.fork(state, s)
        f = future(env, greedy)
        if s in futures:
            assert same(futures[s], f) and futures[s]["episode"] == f["episode"]
        futures[s] = f
    # the human's future is redrawn: some other seed gives another future
    assert any(not same(futures[1], futures[s]) for s in (2, 3, 4))
    # a fork starts from the state: the decision at the fork sees the snapshot's time
    env.fork(state, 9)
    assert env.sim_time_s == state.time


@pytest.mark.parametrize("human_seed", [1, 2])
def test_fork_equals_the_cpp_fork(config, greedy, human_seed):
    ref = hrc_twin._core.reference_episode(config, "greedy", SEED, fork_after=FORK_AFTER,
                                           human_seed=human_seed)
    env = hrc_twin.Env(config)
    greedy.reset(SEED)
    env.reset(seed=SEED)
    advance(env, greedy, FORK_AFTER)
    snap = env.snapshot()
    forked = hrc_twin.Env(config)
    forked.fork(snap, human_seed)
    f = future(forked, greedy)
    assert f["obs"].shape == ref["obs"].shape
    assert np.array_equal(f["obs"], ref["obs"])
    assert np.array_equal(f["masks"], ref["masks"])
    assert np.array_equal(f["actions"], ref["actions"])
    assert np.array_equal(f["rewards"], ref["rewards"])
    assert without_seed(f["episode"]) == without_seed(ref["episode"])
    assert f["episode"]["decisions"] == FORK_AFTER + len(ref["actions"])


def test_state_bytes_round_trip(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    advance(env, greedy, FORK_AFTER)
    state = env.snapshot()
    data = state.to_bytes()
    assert isinstance(data, bytes) and len(data) > 100
    first = future(env, greedy)
    fresh = hrc_twin.Env(config)
    back = fresh.state_from_bytes(data)
    assert isinstance(back, hrc_twin.EnvState)
    assert back.to_bytes() == data
    assert back.time == state.time and back.done == state.done
    fresh.restore(back)
    second = future(fresh, greedy)
    assert same(first, second)
    assert without_seed(first["episode"]) == without_seed(second["episode"])
    # forks from the bytes' state equal forks from the snapshot
    env.fork(state, 3)
    fresh.fork(back, 3)
    assert same(future(env, greedy), future(fresh, greedy))


def test_malformed_state_bytes_raise_value_error(config, greedy):
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    data = env.snapshot().to_bytes()
    for bad in (b"", b"garbage", data[: len(data) // 2]):
        with pytest.raises(ValueError, match="environment state"):
            env.state_from_bytes(bad)
    # the environment is unharmed: its episode runs on as a fresh one does
    fresh = hrc_twin.Env(config)
    fresh.reset(seed=SEED)
    assert same(future(env, greedy), future(fresh, greedy))


def test_state_of_another_cell_is_refused(repo_root, config, greedy):
    kitting = hrc_twin.Env(cell=str(repo_root / "configs" / "cells" / "kitting.yaml"))
    kitting.reset(seed=1)
    state = kitting.snapshot()
    env = hrc_twin.Env(config)
    env.reset(seed=SEED)
    obs = env.observe()
    with pytest.raises(ValueError, match="another model"):
        env.restore(state)
    with pytest.raises(ValueError, match="another model"):
        env.fork(state, 1)
    with pytest.raises(ValueError, match="another model"):
        env.state_from_bytes(state.to_bytes())
    # still the episode of SEED
    assert np.array_equal(env.observe(), obs)
    fresh = hrc_twin.Env(config)
    fresh.reset(seed=SEED)
    assert same(future(env, greedy), future(fresh, greedy))
