"""Masked PPO on hrc_twin.VecEnv in one file (CleanRL style, torch on the CPU).

The recipe is hrc_train's (docs/training.md, "Masked PPO details"; sb3-contrib MaskablePPO):
its hyperparameters are read from the config's `learner:` section (configs/default.yaml, then
--config, then --set, exactly as hrc_train reads them), and each can be overridden by its flag.
Not here: the DAgger imitation rounds of the default recipe (learner.imitation_*), so compare
with `hrc_train --set learner.imitation_rounds=0`. Observations are already normalized to
[-1, 1] by the observation table: there is no running normalizer.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/masked_ppo.py --out runs/py_ppo \
        --set learner.imitation_rounds=0 [--total-steps 3000000 | --wall-seconds 300]

Writes OUT/metrics.csv (one row per iteration), OUT/model.pt (the state dict) and OUT/eval.json
(greedy actions on --eval-episodes seeds from --eval-seed in --eval-physics mode: Table 1's
episodes with the defaults).
"""

import argparse
import csv
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch
import torch.nn as nn
import yaml

import hrc_twin

HUGE_NEG = -1e8  # the logit of invalid actions (sb3-contrib's; -inf would give NaN entropies)
HYPER = {  # the learner.* keys that have a flag (--n-steps, ...), with their types
    "n_steps": int, "batch_size": int, "n_epochs": int, "learning_rate": float, "gamma": float,
    "gae_lambda": float, "clip_range": float, "clip_range_vf": float, "ent_coef": float,
    "vf_coef": float, "max_grad_norm": float, "target_kl": float, "hidden": int, "depth": int,
    "anneal_lr": lambda s: s.lower() in ("1", "true", "yes"),
    "normalize_advantage": lambda s: s.lower() in ("1", "true", "yes"),
    "activation": str,
}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--envs", type=int, default=8, help="environments in the VecEnv")
    p.add_argument("--config", default=None, help="a YAML config file (as hrc_train --config)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a config override (as hrc_train --set), repeatable")
    p.add_argument("--total-steps", type=int, default=None,
                   help="environment steps over all envs (default: learner.total_steps)")
    p.add_argument("--wall-seconds", type=float, default=0,
                   help="also stop before an iteration predicted (from the last one) to end "
                        "after this many seconds of training (0: no budget); the lr then "
                        "anneals over the budget too")
    p.add_argument("--seed", type=int, default=0, help="torch seed; env i runs seeds seed+i+N*k")
    p.add_argument("--threads", type=int, default=0, help="VecEnv threads (0: all cores)")
    p.add_argument("--torch-threads", type=int, default=1, help="torch.set_num_threads")
    p.add_argument("--out", default="runs/python_ppo", help="output folder")
    p.add_argument("--eval-episodes", type=int, default=50)
    p.add_argument("--eval-seed", type=int, default=1000000)
    p.add_argument("--eval-physics", default="dynamic", choices=["dynamic", "kinematic"])
    p.add_argument("--eval-threads", type=int, default=2, help="evaluation threads (one Env each)")
    for name, kind in HYPER.items():
        p.add_argument("--" + name.replace("_", "-"), type=kind, default=None,
                       help=f"default: the config's learner.{name}")
    return p.parse_args()


def layer(inp, out, gain):
    """A linear layer with sb3's orthogonal init and zero bias."""
    lin = nn.Linear(inp, out)
    nn.init.orthogonal_(lin.weight, gain)
    nn.init.zeros_(lin.bias)
    return lin


def mlp(inp, out, hidden, depth, activation, out_gain):
    act = {"tanh": nn.Tanh, "relu": nn.ReLU}[activation]
    layers = []
    for _ in range(depth):
        layers += [layer(inp, hidden, np.sqrt(2)), act()]
        inp = hidden
    return nn.Sequential(*layers, layer(inp, out, out_gain))


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs, as MaskablePPO's MlpPolicy (gains sqrt 2, 0.01, 1)."""

    def __init__(self, obs_dim, num_actions, hidden, depth, activation):
        super().__init__()
        self.actor = mlp(obs_dim, num_actions, hidden, depth, activation, 0.01)
        self.critic = mlp(obs_dim, 1, hidden, depth, activation, 1.0)

    def value(self, obs):
        return self.critic(obs).squeeze(-1)

    def masked_logits(self, obs, mask):
        return torch.where(mask, self.actor(obs), torch.tensor(HUGE_NEG))

    def dist(self, obs, mask):
        """The categorical distribution over the valid actions of `mask` (bool)."""
        return torch.distributions.Categorical(logits=self.masked_logits(obs, mask))


def gae(rewards, values, starts, last_value, last_start, gamma, lam):
    """sb3's GAE: starts[t] marks that obs t began an episode (t - 1 ended its predecessor)."""
    T = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(last_value)
    for t in reversed(range(T)):
        nonterminal = 1.0 - (last_start if t == T - 1 else starts[t + 1])
        next_value = last_value if t == T - 1 else values[t + 1]
        delta = rewards[t] + gamma * next_value * nonterminal - values[t]
        last = delta + gamma * lam * nonterminal * last
        adv[t] = last
    return adv, adv + values


def evaluate(model, config, episodes, seed, threads):
    """Greedy (most likely valid action) episodes of seeds seed ... seed+episodes-1, as hrc_eval."""
    def run(seeds):
        env, out = hrc_twin.Env(config), []
        for s in seeds:
            obs, info = env.reset(seed=s)
            while True:
                with torch.no_grad():  # the first largest valid logit, as hrc_eval acts
                    logits = model.masked_logits(torch.from_numpy(obs),
                                                 torch.from_numpy(info["action_mask"]))
                obs, _, terminated, truncated, info = env.step(int(logits.argmax()))
                if terminated or truncated:
                    out.append(info["episode"])
                    break
        return out
    chunks = [range(seed + k, seed + episodes, threads) for k in range(threads)]
    with ThreadPoolExecutor(threads) as pool:  # Env.step releases the GIL
        results = sorted((e for c in pool.map(run, chunks) for e in c), key=lambda e: e["seed"])
    return results


def main():
    args = parse_args()
    torch.set_num_threads(args.torch_threads)
    torch.manual_seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    config = hrc_twin.make_config(args.config, args.set)
    hp = yaml.safe_load(config.yaml())["learner"]  # the recipe hrc_train would use
    hp.update({k: getattr(args, k) for k in HYPER if getattr(args, k) is not None})
    total_steps = args.total_steps or hp["total_steps"]
    if hp["imitation_rounds"]:
        print(f"note: learner.imitation_rounds={hp['imitation_rounds']} ignored (no DAgger here)")

    envs = hrc_twin.VecEnv(args.envs, config, threads=args.threads, seed=args.seed)
    N, D, A, T = envs.num_envs, envs.obs_dim, envs.num_actions, hp["n_steps"]
    model = ActorCritic(D, A, hp["hidden"], hp["depth"], hp["activation"])
    optimizer = torch.optim.Adam(model.parameters(), lr=hp["learning_rate"], eps=1e-5)
    iterations = -(-total_steps // (T * N))  # as hrc_train: whole updates of T * N steps
    print(f"{envs!r}, {envs.threads} threads; {iterations} iterations of {T} x {N} steps; "
          f"learner: {hp}")

    # rollout storage: numpy arrays (the env's rows are copied in) and torch views of them
    obs_np = np.zeros((T, N, D), np.float32)
    mask_np = np.zeros((T, N, A), bool)
    rew_np = np.zeros((T, N), np.float32)
    start_np = np.zeros((T, N), np.float32)
    obs_t, mask_t, rew_t, start_t = map(torch.from_numpy, (obs_np, mask_np, rew_np, start_np))
    act_t, logp_t, val_t = torch.zeros(T, N, dtype=torch.long), torch.zeros(T, N), torch.zeros(T, N)

    columns = ["iteration", "env_steps", "wall_s", "collect_s", "update_s", "steps_per_s",
               "episodes", "mean_return", "mean_cycle_time_min", "mean_halts", "success_rate",
               "env_step_s", "collect_steps_per_s", "learning_rate", "policy_loss", "value_loss",
               "entropy", "approx_kl", "clip_fraction"]
    log = open(os.path.join(args.out, "metrics.csv"), "w", newline="")
    writer = csv.DictWriter(log, columns)
    writer.writeheader()

    obs, infos = envs.reset()
    mask = infos["action_mask"]
    episode_start = np.ones(N, np.float32)
    steps, start, last_iter_s = 0, time.monotonic(), 0.0
    for it in range(1, iterations + 1):
        elapsed = time.monotonic() - start
        if args.wall_seconds and elapsed + last_iter_s > args.wall_seconds:
            break
        progress = steps / total_steps
        if args.wall_seconds:
            progress = max(progress, elapsed / args.wall_seconds)
        lr = hp["learning_rate"] * (max(0.0, 1.0 - progress) if hp["anneal_lr"] else 1.0)
        for group in optimizer.param_groups:
            group["lr"] = lr

        # collect T steps of every environment with the current policy
        t0, env_s, finished = time.monotonic(), 0.0, []
        for t in range(T):
            obs_np[t], mask_np[t], start_np[t] = obs, mask, episode_start  # copies of the views
            with torch.no_grad():
                d = model.dist(obs_t[t], mask_t[t])
                action = d.sample()
                act_t[t], logp_t[t], val_t[t] = action, d.log_prob(action), model.value(obs_t[t])
            t1 = time.monotonic()
            obs, reward, terminated, truncated, infos = envs.step(action.numpy())
            env_s += time.monotonic() - t1
            rew_np[t] = reward
            mask = infos["action_mask"]
            episode_start = (terminated | truncated).astype(np.float32)
            if "_episode" in infos:
                # a truncated (not terminated) episode is bootstrapped with gamma V(final obs)
                cut = truncated & ~terminated
                if cut.any():
                    with torch.no_grad():
                        v = model.value(torch.from_numpy(infos["final_obs"][cut]))
                    rew_t[t][torch.from_numpy(cut)] += hp["gamma"] * v
                ep = infos["episode"]
                for i in np.flatnonzero(infos["_episode"]):
                    finished.append({k: ep[k][i] for k in ("r", "cycle_time_min", "halts",
                                                           "success")})
        with torch.no_grad():
            last_value = model.value(torch.from_numpy(obs.copy()))
        adv_t, ret_t = gae(rew_t, val_t, start_t, last_value, torch.from_numpy(episode_start),
                           hp["gamma"], hp["gae_lambda"])
        steps += T * N
        collect_s = time.monotonic() - t0

        # update: n_epochs over shuffled minibatches of the flattened rollout
        t0 = time.monotonic()
        b_obs, b_mask = obs_t.reshape(-1, D), mask_t.reshape(-1, A)
        b_act, b_logp, b_val = act_t.reshape(-1), logp_t.reshape(-1), val_t.reshape(-1)
        b_adv, b_ret = adv_t.reshape(-1), ret_t.reshape(-1)
        B, mb, stats, stop = T * N, hp["batch_size"], [], False
        for epoch in range(hp["n_epochs"]):
            for idx in torch.randperm(B).split(mb):
                d = model.dist(b_obs[idx], b_mask[idx])
                log_ratio = d.log_prob(b_act[idx]) - b_logp[idx]
                ratio = log_ratio.exp()
                approx_kl = ((ratio - 1) - log_ratio).mean().item()
                if hp["target_kl"] and approx_kl > 1.5 * hp["target_kl"]:
                    stop = True
                    break
                adv = b_adv[idx]
                if hp["normalize_advantage"] and len(idx) > 1:
                    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                clip = hp["clip_range"]
                policy_loss = -torch.min(adv * ratio, adv * ratio.clamp(1 - clip, 1 + clip)).mean()
                value = model.value(b_obs[idx])
                if hp["clip_range_vf"] > 0:
                    c = hp["clip_range_vf"]
                    value = b_val[idx] + (value - b_val[idx]).clamp(-c, c)
                value_loss = nn.functional.mse_loss(b_ret[idx], value)
                entropy = d.entropy().mean()  # invalid actions have probability 0: valid only
                loss = policy_loss - hp["ent_coef"] * entropy + hp["vf_coef"] * value_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(model.parameters(), hp["max_grad_norm"])
                optimizer.step()
                clipped = ((ratio - 1).abs() > clip).float().mean().item()
                stats.append((policy_loss.item(), value_loss.item(), entropy.item(), approx_kl,
                              clipped))
            if stop:
                break
        update_s = time.monotonic() - t0
        last_iter_s = collect_s + update_s

        means = {k: float(np.mean([e[k] for e in finished])) if finished else float("nan")
                 for k in ("r", "cycle_time_min", "halts", "success")}
        s = np.mean(stats, axis=0) if stats else [float("nan")] * 5
        row = dict(iteration=it, env_steps=steps, wall_s=round(time.monotonic() - start, 3),
                   collect_s=round(collect_s, 3), update_s=round(update_s, 3),
                   steps_per_s=round(T * N / last_iter_s, 1), episodes=len(finished),
                   mean_return=means["r"], mean_cycle_time_min=means["cycle_time_min"],
                   mean_halts=means["halts"], success_rate=means["success"],
                   env_step_s=round(env_s, 3), collect_steps_per_s=round(T * N / collect_s, 1),
                   learning_rate=lr, policy_loss=s[0], value_loss=s[1], entropy=s[2],
                   approx_kl=s[3], clip_fraction=s[4])
        writer.writerow(row)
        log.flush()
        print(f"[{it}/{iterations}] {steps} steps {row['wall_s']:.0f} s: collect {collect_s:.2f} s "
              f"(env {env_s:.2f} s, {row['collect_steps_per_s']:.0f} steps/s), update "
              f"{update_s:.2f} s; {len(finished)} episodes: return {means['r']:.2f}, cycle "
              f"{means['cycle_time_min']:.2f} min, halts {means['halts']:.2f}, success "
              f"{means['success']:.0%}", flush=True)
    log.close()
    train_s = time.monotonic() - start
    torch.save(model.state_dict(), os.path.join(args.out, "model.pt"))

    if args.eval_episodes <= 0:
        return
    # Table 1's evaluation: greedy actions, fixed seeds never used in training, dynamic physics
    t0 = time.monotonic()
    eval_config = hrc_twin.make_config(config, physics=args.eval_physics)
    episodes = evaluate(model, eval_config, args.eval_episodes, args.eval_seed, args.eval_threads)
    result = {"train_steps": steps, "train_wall_s": round(train_s, 2), "episodes": len(episodes),
              "seed": args.eval_seed, "physics": args.eval_physics,
              "eval_wall_s": round(time.monotonic() - t0, 2)}
    for k in ("cycle_time_min", "halts", "success"):
        values = [e[k] for e in episodes]
        result[k] = float(np.mean(values))
        result[k + "_std"] = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    result["episode_rows"] = [{k: e[k] for k in ("seed", "cycle_time_min", "halts", "success")}
                              for e in episodes]
    with open(os.path.join(args.out, "eval.json"), "w") as f:
        json.dump(result, f, indent=1, default=float)
    print(f"eval ({len(episodes)} episodes from seed {args.eval_seed}, {args.eval_physics}): "
          f"cycle time {result['cycle_time_min']:.2f} min, halts {result['halts']:.2f}, "
          f"success {result['success']:.0%}  ({result['eval_wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
