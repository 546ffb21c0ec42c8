"""A training-recipe search: Optuna (Debian's python3-optuna) proposes learner.* settings, each
trial is an `hrc_train` run, pruned on its metrics.csv as it grows, and scored by `hrc_eval` on
validation seeds that are neither training seeds nor Table 1's.

    apt-get install -y python3-optuna
    /usr/bin/python3 examples/python/search.py --trials 8 --steps 300000 --out runs/search

Each trial: `hrc_train --envs E --steps S --set learner.KEY=VALUE ... --no-eval --quiet`; while it
runs, every new row of its metrics.csv reports the training episodes' score (below) to the
trial, and Optuna's median pruner stops a trial (the process is terminated) whose score falls
below the median of earlier trials at the same step. A finished trial is evaluated with
`hrc_eval --policy RUN --episodes V --seed 500000` (validation seeds) and its score is the
study's objective. The score of a set of episodes is -(cycle time in minutes) - halt_weight *
halts, minus 60 for each unfinished order: higher is better. The study (SQLite) survives an
interruption: run the command again to continue it.
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import time

import optuna

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def score(cycle_min, halts, success, halt_weight):
    return -cycle_min - halt_weight * halts - 60.0 * (1.0 - success)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", default=os.path.join(REPO, "build"), help="the build folder")
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--steps", type=int, default=300000, help="PPO steps per trial")
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--halt-weight", type=float, default=3.5,
                   help="minutes a halt costs in the score (the experiments' ~3.5 min per halt)")
    p.add_argument("--validation-episodes", type=int, default=20)
    p.add_argument("--validation-seed", type=int, default=500000)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a fixed override of every trial (as hrc_train --set)")
    p.add_argument("--out", default=os.path.join(REPO, "runs", "search"))
    p.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    return p.parse_args()


def propose(trial):
    """The searched learner.* keys (configs/default.yaml documents each)."""
    return {
        "learner.learning_rate": trial.suggest_float("learning_rate", 3e-5, 1e-3, log=True),
        "learner.ent_coef": trial.suggest_float("ent_coef", 1e-4, 3e-2, log=True),
        "learner.n_epochs": trial.suggest_int("n_epochs", 3, 12),
        "learner.clip_range": trial.suggest_float("clip_range", 0.1, 0.3),
        "learner.gae_lambda": trial.suggest_float("gae_lambda", 0.9, 0.99),
    }


def read_rows(path, seen):
    """The rows of metrics.csv after the first `seen` (a file still being written)."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows[seen:]


def run_trial(trial, args):
    keys = propose(trial)
    run = os.path.join(args.out, f"trial_{trial.number:03d}")
    cmd = [os.path.join(args.build, "hrc_train"), "--envs", str(args.envs), "--steps",
           str(args.steps), "--out", run, "--force", "--no-eval", "--quiet"]
    for kv in args.set + [f"{k}={v}" for k, v in keys.items()]:
        cmd += ["--set", kv]
    log = open(run + ".log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    metrics, seen = os.path.join(run, "metrics.csv"), 0
    try:
        while proc.poll() is None:
            time.sleep(2)
            for row in read_rows(metrics, seen):
                seen += 1
                if not row["ep_cycle_time_min_mean"]:
                    continue
                value = score(float(row["ep_cycle_time_min_mean"]), float(row["ep_halts_mean"]),
                              float(row["ep_success_rate"]), args.halt_weight)
                trial.report(value, int(row["timesteps"]))
                if trial.should_prune():
                    proc.terminate()
                    proc.wait()
                    raise optuna.TrialPruned()
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()
    if proc.returncode != 0:
        raise RuntimeError(f"trial {trial.number}: hrc_train exited {proc.returncode} "
                           f"(see {run}.log)")
    # validation: seeds neither training (seed + i + N k from 0) nor Table 1 (from 1000000) uses
    result = os.path.join(run, "validation.json")
    subprocess.run([os.path.join(args.build, "hrc_eval"), "--policy", run, "--episodes",
                    str(args.validation_episodes), "--seed", str(args.validation_seed), "--json",
                    result] + sum((["--set", kv] for kv in args.set), []),
                   check=True, stdout=subprocess.DEVNULL)
    metrics = json.load(open(result))["metrics"]  # means {mean, std, ci95}; rates a number
    m = {k: v["mean"] if isinstance(v, dict) else v for k, v in metrics.items()}
    trial.set_user_attr("run", run)
    for k in ("cycle_time_min", "halts", "success_rate"):
        trial.set_user_attr(k, m[k])
    return score(m["cycle_time_min"], m["halts"], m["success_rate"], args.halt_weight)


def main():
    args = parse_args()
    os.makedirs(args.out, exist_ok=True)
    study = optuna.create_study(
        study_name="hrc_recipe", direction="maximize", load_if_exists=True,
        storage=f"sqlite:///{os.path.join(args.out, 'study.db')}",
        sampler=optuna.samplers.TPESampler(seed=args.seed),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=args.steps // 4))
    study.optimize(lambda t: run_trial(t, args), n_trials=args.trials)
    print("| trial | state | score | cycle time (min) | halts | success | settings |")
    print("|---|---|---|---|---|---|---|")
    for t in study.trials:
        a = t.user_attrs
        value = f"{t.value:.2f}" if t.value is not None else "-"
        print(f"| {t.number} | {t.state.name.lower()} | {value} | "
              f"{a.get('cycle_time_min', float('nan')):.2f} | {a.get('halts', float('nan')):.2f} | "
              f"{a.get('success_rate', float('nan')):.0%} | {t.params} |")
    if any(t.value is not None for t in study.trials):
        best = study.best_trial
        print(f"\nbest: trial {best.number}, score {best.value:.2f}: "
              + " ".join(f"--set learner.{k}={v:.6g}" for k, v in best.params.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
