"""hrc_twin.VecEnv: batch shapes, zero-copy buffers, same-step autoreset against single Envs,
episode statistics against hrc_eval, determinism across thread counts, bad actions."""

import numpy as np
import pytest

import hrc_twin
from conftest import EVAL_EPISODES, EVAL_SEED


@pytest.fixture(scope="module")
def trained(proactive_run, config):
    return hrc_twin.load_policy(str(proactive_run), config)


def single_episode(config, policy, seed):
    """obs before each decision, masks, rewards, the last obs of the episode of `seed` on one Env
    driven by the trained `policy`."""
    env = hrc_twin.Env(config)
    obs, info = env.reset(seed=seed)
    out = {"obs": [], "masks": [], "rewards": []}
    while True:
        out["obs"].append(obs)
        out["masks"].append(info["action_mask"])
        obs, reward, terminated, truncated, info = env.step(policy(obs, info["action_mask"]))
        out["rewards"].append(reward)
        if terminated or truncated:
            out["last_obs"] = obs
            out["episode"] = info["episode"]
            return out


def test_shapes_and_dtypes(config):
    n = 3
    vec = hrc_twin.VecEnv(n, config, threads=1, seed=5)
    d, a = config.obs_dim, config.num_actions
    assert vec.num_envs == n and vec.obs_dim == d and vec.num_actions == a
    assert vec.threads == 1
    assert vec.observation_space.shape == (n, d)
    assert vec.single_observation_space.shape == (d,)
    assert vec.single_action_space.n == a
    assert list(vec.action_space.nvec) == [a] * n
    obs, infos = vec.reset()
    assert obs.shape == (n, d) and obs.dtype == np.float32
    assert np.all(obs >= -1.0) and np.all(obs <= 1.0)
    mask = infos["action_mask"]
    assert mask.shape == (n, a) and mask.dtype == np.bool_
    assert np.array_equal(vec.action_masks(), mask)
    actions = np.argmax(mask, axis=1)
    out = vec.step(actions)
    assert len(out) == 5
    obs, rewards, terminated, truncated, infos = out
    assert obs.shape == (n, d) and obs.dtype == np.float32
    assert rewards.shape == (n,) and rewards.dtype == np.float32
    assert terminated.shape == (n,) and terminated.dtype == np.bool_
    assert truncated.shape == (n,) and truncated.dtype == np.bool_
    assert infos["action_mask"].shape == (n, a)
    # the first obs of environment i is the reset of seed + i
    env = hrc_twin.Env(config)
    first, _ = vec.reset()
    for i in range(n):
        assert np.array_equal(first[i], env.reset(seed=5 + i)[0]), i


def test_arrays_are_read_only_views_of_the_buffers(config):
    vec = hrc_twin.VecEnv(2, config, threads=1, seed=0)
    obs0, infos = vec.reset()
    snapshot = obs0.copy()
    assert not obs0.flags.writeable
    with pytest.raises(ValueError):
        obs0[0, 0] = 0.5
    obs1, rewards, terminated, _, infos1 = vec.step(np.argmax(infos["action_mask"], axis=1))
    assert np.shares_memory(obs0, obs1)
    assert np.shares_memory(infos["action_mask"], infos1["action_mask"])
    for a in (obs1, rewards, terminated, infos1["action_mask"]):
        assert not a.flags.writeable
    # the first array now shows the new observation: the next step overwrote the buffer
    assert np.array_equal(obs0, obs1) and not np.array_equal(obs0, snapshot)


def test_copy_true_returns_copies(config):
    vec = hrc_twin.VecEnv(2, config, threads=1, seed=0, copy=True)
    obs0, infos = vec.reset()
    kept = obs0.copy()
    obs1, rewards, _, _, infos1 = vec.step(np.argmax(infos["action_mask"], axis=1))
    assert not np.shares_memory(obs0, obs1)
    assert not np.shares_memory(infos["action_mask"], infos1["action_mask"])
    assert np.array_equal(obs0, kept) and not np.array_equal(obs1, kept)
    assert obs1.flags.writeable and rewards.flags.writeable
    inside = vec._buf["obs"].copy()
    assert np.array_equal(inside, obs1)
    obs1[:] = 0.25  # a copy: the environment's buffer is untouched
    assert np.array_equal(vec._buf["obs"], inside)


def test_metadata_autoreset_mode():
    assert hrc_twin.VecEnv.metadata["autoreset_mode"] == hrc_twin.AutoresetMode.SAME_STEP
    assert hrc_twin.AutoresetMode.SAME_STEP.value == "SameStep"


def test_same_step_autoreset_against_single_envs(config, trained):
    n, seed = 2, 300
    refs = [single_episode(config, trained, seed + i) for i in range(n)]
    nexts = [hrc_twin.Env(config).reset(seed=seed + i + n) for i in range(n)]
    vec = hrc_twin.VecEnv(n, config, threads=2, seed=seed)
    obs, infos = vec.reset()
    ended_at = [None] * n
    t = 0
    while any(e is None for e in ended_at):
        for i in range(n):
            if ended_at[i] is None:
                assert np.array_equal(obs[i], refs[i]["obs"][t]), (i, t)
                assert np.array_equal(infos["action_mask"][i], refs[i]["masks"][t]), (i, t)
        actions = trained(obs, infos["action_mask"])
        assert actions.dtype == np.int64 and actions.shape == (n,)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        ended = terminated | truncated
        for i in range(n):
            if ended_at[i] is not None:
                continue
            assert rewards[i] == np.float32(refs[i]["rewards"][t]), (i, t)
            last = t == len(refs[i]["rewards"]) - 1
            assert bool(ended[i]) == last, (i, t)
            if last:
                ended_at[i] = t
                for key in ("final_obs", "_final_obs", "final_info", "_final_info", "episode",
                            "_episode"):
                    assert key in infos, key
                assert infos["_final_obs"][i] and infos["_final_info"][i] and infos["_episode"][i]
                assert np.array_equal(infos["final_obs"][i], refs[i]["last_obs"])
                # same step: the returned row is already the next episode's first observation
                assert np.array_equal(obs[i], nexts[i][0])
                assert np.array_equal(infos["action_mask"][i], nexts[i][1]["action_mask"])
                final = infos["final_info"]["episode"]
                assert infos["final_info"]["_episode"][i]
                for key, value in refs[i]["episode"].items():
                    assert infos["episode"][key][i] == value, (i, key)
                    assert final[key][i] == value, (i, key)
        if not ended.any():
            assert "final_obs" not in infos and "episode" not in infos
        else:
            assert np.array_equal(infos["_episode"], ended)
        t += 1


def test_episode_statistics_equal_hrc_eval(config, trained, proactive_run, eval_csv, match_row):
    n = EVAL_EPISODES
    rows = eval_csv(str(proactive_run), EVAL_EPISODES, EVAL_SEED)
    vec = hrc_twin.VecEnv(n, config, threads=2, seed=EVAL_SEED)
    obs, infos = vec.reset()
    firsts = [None] * n
    for _ in range(2000):
        obs, _, _, _, infos = vec.step(trained(obs, infos["action_mask"]))
        if "episode" in infos:
            for i in np.flatnonzero(infos["_episode"]):
                if firsts[i] is None:
                    firsts[i] = {k: v[i].item() for k, v in infos["episode"].items()}
        if all(f is not None for f in firsts):
            break
    assert all(f is not None for f in firsts), "an episode did not end in 2000 steps"
    for i, (episode, row) in enumerate(zip(firsts, rows)):
        assert episode["seed"] == EVAL_SEED + i
        match_row(episode, row, f"VecEnv env {i}")


def _run(config, threads, steps=150, n=4, seed=60):
    vec = hrc_twin.VecEnv(n, config, threads=threads, seed=seed, copy=True)
    rng = np.random.default_rng(0)
    obs, infos = vec.reset()
    seq_obs, seq_rew, episodes = [obs], [], []
    for _ in range(steps):
        mask = infos["action_mask"]
        # a valid action per row drawn from a fixed stream
        actions = np.array([rng.choice(np.flatnonzero(m)) for m in mask])
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        seq_obs.append(obs)
        seq_rew.append(rewards)
        if "episode" in infos:
            episodes.append({k: v.copy() for k, v in infos["episode"].items()})
    return np.array(seq_obs), np.array(seq_rew), episodes


def test_threads_do_not_change_the_sequences(config):
    a = _run(config, threads=1)
    b = _run(config, threads=2)
    assert np.array_equal(a[0], b[0])
    assert np.array_equal(a[1], b[1])
    assert len(a[2]) == len(b[2])
    for x, y in zip(a[2], b[2]):
        assert x.keys() == y.keys()
        for key in x:
            assert np.array_equal(x[key], y[key]), key


def test_bad_actions_name_the_environment(config):
    vec = hrc_twin.VecEnv(3, config, threads=1, seed=0)
    obs, infos = vec.reset()
    before = obs.copy()
    mask = infos["action_mask"]
    good = np.argmax(mask, axis=1)
    invalid = int(np.flatnonzero(~mask[1])[0])
    bad = good.copy()
    bad[1] = invalid
    with pytest.raises(ValueError, match=r"actions\[1\].*not valid"):
        vec.step(bad)
    bad = good.copy()
    bad[2] = config.num_actions
    with pytest.raises(ValueError, match=r"actions\[2\].*outside"):
        vec.step(bad)
    bad = good.copy()
    bad[0] = -1
    with pytest.raises(ValueError, match=r"actions\[0\].*outside"):
        vec.step(bad)
    with pytest.raises(ValueError, match="shape"):
        vec.step(good[:2])
    with pytest.raises(ValueError, match="shape"):
        vec.step(good[None, :])
    # nothing stepped: the state is the reset's, and a valid step still works
    assert np.array_equal(vec._buf["obs"], before)
    obs, *_ = vec.step(good)
    assert not np.array_equal(obs, before)


def test_non_integer_actions_are_refused(config):
    vec = hrc_twin.VecEnv(2, config, threads=1, seed=0)
    obs, infos = vec.reset()
    before = obs.copy()
    good = np.argmax(infos["action_mask"], axis=1)
    with pytest.raises(ValueError, match=r"actions"):
        vec.step(good + 0.5)  # would truncate to the valid actions
    with pytest.raises(ValueError, match=r"actions"):
        vec.step(good.astype(np.int64) + 2**32)  # would wrap to the valid actions
    assert np.array_equal(vec._buf["obs"], before)


def test_bad_seeds_raise_value_error(config):
    with pytest.raises(ValueError, match="seed"):
        hrc_twin.VecEnv(2, config, seed=-1)
    vec = hrc_twin.VecEnv(2, config, threads=1)
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=-1)
    with pytest.raises(ValueError, match="num_envs"):
        hrc_twin.VecEnv(0, config)
    with pytest.raises(ValueError, match="options"):
        vec.reset(options={"x": 1})
    with pytest.raises(RuntimeError, match="reset"):
        vec.step([8, 8])


def test_reset_with_a_seed_starts_over_and_without_continues(config, trained):
    vec = hrc_twin.VecEnv(2, config, threads=1, seed=7, copy=True)
    first, infos = vec.reset(seed=7)
    obs = first
    for _ in range(2000):
        obs, _, terminated, truncated, infos = vec.step(trained(obs, infos["action_mask"]))
        if (terminated | truncated).any():
            break
    ended = terminated | truncated
    assert ended.any()
    # reset() restarts the current episodes: an ended env is on its next seed (7 + i + 2)
    env = hrc_twin.Env(config)
    cont, _ = vec.reset()
    for i in range(2):
        assert np.array_equal(cont[i], env.reset(seed=7 + i + 2 * int(ended[i]))[0]), i
    # reset(seed=7), even the seed it already has, starts over at seeds 7 and 8
    again, _ = vec.reset(seed=7)
    assert np.array_equal(again, first)
