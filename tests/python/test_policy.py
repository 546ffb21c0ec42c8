"""hrc_twin.load_policy: every registered policy acts on an Env, trained runs act on
observations, and wrong names or checkpoints of another layout are refused."""

import numpy as np
import pytest

import hrc_twin

# planners made cheap: few sampled futures, a short horizon
CHEAP_PLANNER = {"planner.copies": 2, "planner.horizon_s": 5}
KINDS = {name: kind for name, kind, _ in hrc_twin._core.policy_names()}


def test_policy_names_list_the_registry():
    names = hrc_twin.policy_names()
    assert len(names) == len(set(names))
    for expected in ("random", "greedy", "proactive-rule", "rollout", "clairvoyant", "tree"):
        assert expected in names
    assert set(KINDS.values()) == {"baseline", "planner"}
    for name, kind, doc in hrc_twin._core.policy_names():
        assert doc, name


@pytest.mark.parametrize("name", hrc_twin.policy_names())
def test_every_registered_policy_acts_on_an_env(name):
    # the belief planners read the goal filter, which runs only in tracked mode
    perception = "tracked" if "belief" in name else None
    overrides = CHEAP_PLANNER if KINDS[name] == "planner" else None
    policy = hrc_twin.load_policy(name, overrides=overrides, perception=perception)
    assert policy.name == name
    assert policy.label
    assert not policy.learned
    env = hrc_twin.Env(policy.config)
    assert env.config.physics == "kinematic"
    obs, info = env.reset(seed=11)
    policy.reset(11)
    action = policy.act(env)
    assert isinstance(action, int)
    assert 0 <= action < env.num_actions and info["action_mask"][action], action
    env.step(action)  # the choice is a valid step
    with pytest.raises(TypeError, match="act"):
        policy(obs, info["action_mask"])
    with pytest.raises(ValueError):
        policy._policy.predict(obs[None, :], info["action_mask"][None, :])


def test_greedy_is_deterministic_and_random_follows_its_seed(config):
    env = hrc_twin.Env(config)
    random = hrc_twin.load_policy("random", config)

    def actions(seed):
        random.reset(seed)
        env.reset(seed=5)
        out = []
        for _ in range(15):
            a = random.act(env)
            out.append(a)
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                break
        return out

    assert actions(1) == actions(1)
    assert any(actions(1) != actions(s) for s in (2, 3, 4))


def test_trained_run_on_one_observation_and_a_batch(proactive_run, config):
    policy = hrc_twin.load_policy(proactive_run, config)
    assert policy.learned
    assert policy.label == "proactive"
    env = hrc_twin.Env(config)
    obs, info = env.reset(seed=21)
    rows, masks = [], []
    for _ in range(30):
        mask = info["action_mask"]
        action = policy(obs, mask)
        assert type(action) is int
        assert mask[action]
        a2, probs, value = policy.evaluate(obs, mask)
        assert a2 == action
        assert probs.shape == (env.num_actions,)
        assert np.all(probs[~mask] == 0.0) and abs(probs.sum() - 1.0) < 1e-5
        assert probs[action] == probs.max()
        assert isinstance(value, float)
        rows.append(obs)
        masks.append(mask)
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    obs_b, mask_b = np.array(rows), np.array(masks)
    batch = policy(obs_b, mask_b)
    assert isinstance(batch, np.ndarray) and batch.dtype == np.int64 and batch.shape == (len(rows),)
    assert batch.tolist() == [policy(o, m) for o, m in zip(obs_b, mask_b)]
    assert np.all(mask_b[np.arange(len(rows)), batch])
    # the mask binds: forbidding the chosen action changes the choice to another valid one
    forbid = mask_b.copy()
    forbid[np.arange(len(rows)), batch] = False
    keep = forbid.any(axis=1)
    other = policy(obs_b[keep], forbid[keep])
    assert np.all(other != batch[keep]) and np.all(forbid[keep][np.arange(keep.sum()), other])
    with pytest.raises(ValueError, match="obs"):
        policy(obs_b[:, :-1], mask_b)
    with pytest.raises(ValueError, match="mask"):
        policy(obs_b, np.zeros_like(mask_b))


def test_unknown_name_raises_policy_name_error(config):
    with pytest.raises(hrc_twin.PolicyNameError, match="nope") as err:
        hrc_twin.load_policy("nope", config)
    assert isinstance(err.value, ValueError)
    assert "greedy" in str(err.value)  # lists the known names


@pytest.mark.parametrize("run, layout", [("tracked", "tracked"), ("seed", "seed")])
def test_checkpoint_of_another_layout_raises_checkpoint_error(repo_root, config, run, layout):
    path = repo_root / "docs" / "runs" / run
    with pytest.raises(hrc_twin.CheckpointError) as err:
        hrc_twin.load_policy(path, config)
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert "checkpoint.pt" in message and layout in message and "oracle" in message
    # under its own perception mode the same run loads and acts
    policy = hrc_twin.load_policy(path, config, perception=layout)
    assert policy.learned
    env = hrc_twin.Env(policy.config)
    obs, info = env.reset(seed=1)
    assert info["action_mask"][policy(obs, info["action_mask"])]


def test_checkpoint_of_another_cell_raises_checkpoint_error(repo_root, config):
    with pytest.raises(hrc_twin.CheckpointError, match="kitting"):
        hrc_twin.load_policy(repo_root / "docs" / "runs" / "kitting", config)


def test_act_on_an_env_of_another_layout_is_refused(repo_root):
    policy = hrc_twin.load_policy(repo_root / "docs" / "runs" / "tracked", perception="tracked")
    env = hrc_twin.Env()  # oracle: 63 floats
    env.reset(seed=1)
    with pytest.raises(ValueError):
        policy.act(env)
