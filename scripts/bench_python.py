#!/usr/bin/python3
"""The Python VecEnv's step rate against the C++ VecEnv's, on uniformly random valid actions.

Each of --rounds interleaved rounds measures, each on a fresh VecEnv of the same seed (so all
start from the same episodes), --steps batch steps after --warmup:
  C++ loop        VecEnv._env.bench_random(steps): actions drawn and stepped in C++, no Python
  Python loop     numpy draws the actions from infos["action_mask"], then VecEnv.step(actions)
                  returns its views of the C++ buffers (the target: >= 70% of the C++ rate)
  Python, copies  the same with VecEnv(copy=True): every returned array copied (information)
The table gives env steps/s (num_envs * steps / wall) of the best round and the ratio to C++.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--envs 8] [--steps 2000]
        [--rounds 3] [--threads 0] [--physics kinematic] [--json FILE]
"""

import argparse
import json
import os
import platform
import time

import numpy as np

import hrc_twin

TARGET = 0.70  # the Python loop's rate over the C++ loop's


def random_valid(rng, mask):
    """One uniformly drawn valid action per row of the bool mask (N, A)."""
    return np.where(mask, rng.random(mask.shape), -1.0).argmax(axis=1).astype(np.int32)


def make(args, copy=False):
    env = hrc_twin.VecEnv(args.envs, physics=args.physics, threads=args.threads,
                          seed=args.seed, overrides=args.set, copy=copy)
    env.reset()
    return env


def cpp_loop(args, rnd):
    env = make(args)
    env._env.bench_random(args.warmup, rnd)
    return env._env.bench_random(args.steps, rnd + 1), env.threads


def python_loop(args, rnd, copy):
    env = make(args, copy)
    rng = np.random.default_rng(rnd)
    mask = env.action_masks()
    for _ in range(args.warmup):
        _, _, _, _, infos = env.step(random_valid(rng, mask))
        mask = infos["action_mask"]
    t0 = time.perf_counter()
    for _ in range(args.steps):
        _, _, _, _, infos = env.step(random_valid(rng, mask))
        mask = infos["action_mask"]
    return time.perf_counter() - t0, env.threads


def machine():
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "nproc": len(os.sched_getaffinity(0)), "cpu_count": os.cpu_count(),
            "loadavg_at_start": os.getloadavg(), "python": platform.python_version(),
            "numpy": np.__version__, "platform": platform.platform()}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--steps", type=int, default=2000, help="batch steps per measurement")
    p.add_argument("--warmup", type=int, default=20, help="unmeasured batch steps first")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--threads", type=int, default=0, help="VecEnv threads (0: all cores)")
    p.add_argument("--physics", default="kinematic", choices=["kinematic", "dynamic"])
    p.add_argument("--seed", type=int, default=0, help="the VecEnvs' episode seed")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override (as the apps' --set), repeatable")
    p.add_argument("--json", default=None, help="also write the results here")
    args = p.parse_args()

    info = machine()
    loops = {"C++ loop (bench_random)": lambda r: cpp_loop(args, r),
             "Python loop (views)": lambda r: python_loop(args, r, False),
             "Python loop (copy=True)": lambda r: python_loop(args, r, True)}
    walls = {name: [] for name in loops}
    threads = None
    for r in range(args.rounds):
        for name, loop in loops.items():
            wall, threads = loop(1000 * r)
            walls[name].append(wall)
            print(f"round {r + 1}/{args.rounds} {name}: {args.envs * args.steps / wall:.0f} "
                  f"env steps/s ({wall:.2f} s)", flush=True)

    rate = {name: args.envs * args.steps / min(w) for name, w in walls.items()}
    cpp = rate["C++ loop (bench_random)"]
    print(f"\n{args.envs} envs, {args.physics}, {threads} threads, {args.steps} steps x "
          f"{args.rounds} rounds (best); {info['cpu']}, {info['nproc']} cores, load "
          f"{info['loadavg_at_start'][0]:.2f}\n")
    print("| loop | env steps/s (best) | all rounds | vs C++ |\n|---|---|---|---|")
    for name in loops:
        rounds = ", ".join(f"{args.envs * args.steps / w:.0f}" for w in walls[name])
        print(f"| {name} | {rate[name]:.0f} | {rounds} | {rate[name] / cpp:.1%} |")
    ratio = rate["Python loop (views)"] / cpp
    verdict = "met" if ratio >= TARGET else "MISSED"
    print(f"\nPython / C++ = {ratio:.1%} (target >= {TARGET:.0%}: {verdict})")

    if args.json:
        out = {"envs": args.envs, "steps": args.steps, "warmup": args.warmup,
               "rounds": args.rounds, "threads": threads, "physics": args.physics,
               "overrides": args.set, "machine": info,
               "env_steps_per_s": rate, "walls_s": walls, "python_over_cpp": ratio,
               "copy_over_cpp": rate["Python loop (copy=True)"] / cpp, "target": TARGET,
               "target_met": ratio >= TARGET}
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
