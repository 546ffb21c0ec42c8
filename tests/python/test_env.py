"""hrc_twin.Env: Gymnasium v1 signatures, spaces, determinism, and equality with the C++ episode
loop (hrc_eval's CSV and _core.reference_episode's trace)."""

import math

import numpy as np
import pytest

import hrc_twin
from conftest import EVAL_EPISODES, EVAL_SEED

STEP_INFO = {
    # key: type
    "action_mask": np.ndarray, "halt": bool, "halts": int, "halted_s": float, "slowed_s": float,
    "proximity_s": float, "speed_override": float, "separation_m": float, "sim_time_s": float,
    "duration_s": float, "success": bool, "physics_fault": bool, "redundant_tool_change": bool,
    "needless_wait": bool,
}


def test_reset_returns_obs_and_info(config):
    env = hrc_twin.Env(config)
    obs, info = env.reset(seed=1000)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
    assert obs.shape == (env.obs_dim,) == (config.obs_dim,)
    assert env.obs_dim == sum(f["size"] for f in env.observation_table)
    assert np.all(obs >= -1.0) and np.all(obs <= 1.0)
    assert set(info) == {"action_mask", "seed"}
    assert info["seed"] == 1000
    mask = info["action_mask"]
    assert mask.dtype == np.bool_ and mask.shape == (env.num_actions,) == (config.num_actions,)
    assert mask.any()
    assert np.array_equal(env.action_masks(), mask)
    assert np.array_equal(env.observe(), obs)
    assert not env.done
    assert env.sim_time_s == 0.0


def test_step_signature_info_and_episode(config):
    env = hrc_twin.Env(config)
    greedy = hrc_twin.load_policy("greedy", config)
    greedy.reset(1000)
    obs, info = env.reset(seed=1000)
    rewards, halts, steps = [], 0, 0
    last_time = 0.0
    while True:
        out = env.step(greedy.act(env))
        assert isinstance(out, tuple) and len(out) == 5
        obs, reward, terminated, truncated, info = out
        steps += 1
        assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
        assert obs.shape == (env.obs_dim,)
        assert env.observation_space.contains(obs), obs
        assert np.all(obs >= -1.0) and np.all(obs <= 1.0)
        assert isinstance(reward, float) and math.isfinite(reward)
        assert isinstance(terminated, bool) and isinstance(truncated, bool)
        for key, kind in STEP_INFO.items():
            assert isinstance(info[key], kind), (key, type(info[key]))
        mask = info["action_mask"]
        assert mask.dtype == np.bool_ and mask.shape == (env.num_actions,)
        assert np.array_equal(env.action_masks(), mask)
        assert np.array_equal(env.observe(), obs)
        assert info["halt"] == (info["halts"] > 0)
        assert 0.0 <= info["speed_override"] <= 1.0
        assert info["separation_m"] >= 0.0
        assert info["sim_time_s"] == env.sim_time_s
        assert info["sim_time_s"] > last_time
        assert info["duration_s"] > 0.0
        assert math.isclose(info["sim_time_s"] - last_time, info["duration_s"], rel_tol=1e-9,
                            abs_tol=1e-9)
        last_time = info["sim_time_s"]
        rewards.append(reward)
        halts += info["halts"]
        if terminated or truncated:
            break
        assert "episode" not in info
        assert not env.done
    assert env.done
    assert terminated and not truncated  # greedy finishes the default order within the limit
    assert info["success"]
    episode = info["episode"]
    assert set(episode) == set(hrc_twin.episode_columns()) | {"seed", "r", "l"}
    assert episode["seed"] == 1000
    assert episode["l"] == steps == episode["decisions"]
    assert episode["r"] == sum(rewards) == episode["episode_return"]
    assert episode["halts"] == halts
    assert episode["success"] == 1 and episode["physics_fault"] == 0
    assert math.isclose(episode["cycle_time_min"] * 60.0, last_time, rel_tol=1e-9)
    for key in hrc_twin.episode_columns():
        assert isinstance(episode[key], (int, float)), key
    assert env.episode() == episode


def test_spaces(config):
    env = hrc_twin.Env(config)
    space = env.observation_space
    assert space.shape == (config.obs_dim,)
    assert np.dtype(space.dtype) == np.float32
    assert np.all(space.low == -1.0) and np.all(space.high == 1.0)
    assert space.low.shape == space.high.shape == (config.obs_dim,)
    assert env.action_space.n == env.num_actions == config.num_actions
    assert len(env.action_names) == env.num_actions
    assert env.action_space.contains(0) and env.action_space.contains(env.num_actions - 1)
    assert not env.action_space.contains(env.num_actions)
    obs, info = env.reset(seed=3)
    assert space.contains(obs)
    assert not space.contains(np.full(config.obs_dim, 2.0, dtype=np.float32))
    mask = info["action_mask"].astype(np.int8)
    env.action_space.seed(0)
    for _ in range(20):
        assert info["action_mask"][int(env.action_space.sample(mask))]


def _sequence(env, seed, greedy):
    greedy.reset(seed)
    obs, info = env.reset(seed=seed)
    seq = [obs]
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(greedy.act(env))
        seq.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return np.array(seq), np.array(rewards), info["episode"]


def test_same_seed_gives_the_same_episode(config):
    greedy = hrc_twin.load_policy("greedy", config)
    env = hrc_twin.Env(config)
    a = _sequence(env, 1234, greedy)
    other = _sequence(env, 1235, greedy)  # something else in between
    b = _sequence(env, 1234, greedy)  # the same environment again
    c = _sequence(hrc_twin.Env(config), 1234, greedy)  # a fresh one
    for x in (b, c):
        assert np.array_equal(a[0], x[0]) and np.array_equal(a[1], x[1]) and a[2] == x[2]
    assert other[0].shape != a[0].shape or not np.array_equal(other[0], a[0])


def test_reset_without_seed_continues_from_the_last_seed(config):
    env = hrc_twin.Env(config)
    obs0, info = env.reset()
    assert info["seed"] == 0
    assert np.array_equal(obs0, hrc_twin.Env(config).reset(seed=0)[0])
    env.reset(seed=41)
    obs, info = env.reset()
    assert info["seed"] == 42
    assert np.array_equal(obs, env.reset(seed=42)[0])


@pytest.mark.parametrize("which", ["greedy", "proactive"])
def test_episodes_equal_hrc_eval(which, proactive_run, eval_csv, match_row):
    policy = "greedy" if which == "greedy" else str(proactive_run)
    rows = eval_csv(policy, EVAL_EPISODES, EVAL_SEED)
    episodes = hrc_twin.evaluate(policy, episodes=EVAL_EPISODES, seed=EVAL_SEED)
    assert [e["seed"] for e in episodes] == list(range(EVAL_SEED, EVAL_SEED + EVAL_EPISODES))
    for episode, row in zip(episodes, rows):
        assert row["physics"] == "kinematic"
        match_row(episode, row, f"{which} seed {episode['seed']}")
    # not all episodes alike: the comparison sees the seeds' differences
    assert len({e["episode_return"] for e in episodes}) > 1


def test_time_limit_truncates_like_hrc_eval(eval_csv, match_row):
    sets = ("env.time_limit_min=3",)
    rows = eval_csv("greedy", 2, 77, *sets)
    env = hrc_twin.Env(overrides=list(sets))
    greedy = hrc_twin.load_policy("greedy", env.config)
    for i, row in enumerate(rows):
        greedy.reset(77 + i)
        env.reset(seed=77 + i)
        while True:
            _, _, terminated, truncated, info = env.step(greedy.act(env))
            if terminated or truncated:
                break
        assert truncated and not terminated
        assert info["episode"]["success"] == 0
        assert info["sim_time_s"] >= 180.0
        match_row(info["episode"], row, f"truncated seed {77 + i}")


@pytest.mark.parametrize("seed", [1000, 7])
def test_trace_equals_the_cpp_episode_loop(config, seed):
    ref = hrc_twin._core.reference_episode(config, "greedy", seed)
    n = len(ref["actions"])
    assert ref["obs"].shape == (n, config.obs_dim) and ref["obs"].dtype == np.float32
    assert ref["masks"].shape == (n, config.num_actions) and ref["masks"].dtype == np.bool_
    assert ref["rewards"].shape == (n,)
    env = hrc_twin.Env(config)
    greedy = hrc_twin.load_policy("greedy", config)
    greedy.reset(seed)
    obs, info = env.reset(seed=seed)
    for t in range(n):
        assert np.array_equal(obs, ref["obs"][t]), f"obs of decision {t}"
        assert np.array_equal(info["action_mask"], ref["masks"][t]), f"mask of decision {t}"
        assert greedy.act(env) == ref["actions"][t], f"greedy's choice at decision {t}"
        obs, reward, terminated, truncated, info = env.step(int(ref["actions"][t]))
        assert reward == ref["rewards"][t], f"reward of decision {t}"
        assert (terminated or truncated) == (t == n - 1)
    assert info["episode"] == ref["episode"]


def test_dynamic_physics_equals_hrc_eval_and_the_cpp_loop(eval_csv, match_row):
    # the one dynamic case: a short episode (3 simulated minutes) through MuJoCo's dynamics
    sets = ("env.physics=dynamic", "env.time_limit_min=3")
    rows = eval_csv("greedy", 1, 500, *sets)
    assert rows[0]["physics"] == "dynamic"
    env = hrc_twin.Env(overrides=list(sets))
    assert env.config.physics == "dynamic"
    ref = hrc_twin._core.reference_episode(env.config, "greedy", 500)
    obs, info = env.reset(seed=500)
    for t, action in enumerate(ref["actions"]):
        assert np.array_equal(obs, ref["obs"][t]), t
        assert np.array_equal(info["action_mask"], ref["masks"][t]), t
        obs, reward, terminated, truncated, info = env.step(int(action))
        assert reward == ref["rewards"][t], t
    assert terminated or truncated
    assert info["episode"] == ref["episode"]
    match_row(info["episode"], rows[0], "dynamic seed 500")


def test_render_returns_an_rgb_frame(config):
    env = hrc_twin.Env(config, overrides={"render.width": 320, "render.height": 240})
    env.reset(seed=2)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    greedy = hrc_twin.load_policy("greedy", env.config)
    for _ in range(5):
        env.step(greedy.act(env))
    later = env.render()
    assert later.shape == frame.shape and not np.array_equal(later, frame)
    env.close()
    assert hrc_twin.Env(config, render_mode=None).render() is None
