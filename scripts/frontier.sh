#!/bin/sh
# The scheduling frontier of the README: every policy on Table 1's 50 seeds in dynamic mode,
# the rollout planner, the tree search and their clairvoyant bounds at several values of the
# trade-off knob reward.lambda; the clairvoyant tree search is the bound. Writes
# renders/frontier.{md,csv,png} and copies the table into docs/evaluation.md. About 110 minutes
# on 2 cores (the tree points 11-13 min each).
set -e
cd "$(dirname "$0")/.."
BIN=${BIN:-build}
full="planner.horizon_s=3600@planner.safety_window_s=3600"
$BIN/hrc_frontier --episodes 50 --seed 1000000 --threads 0 --set env.physics=dynamic \
  --point random --point greedy --point proactive-rule \
  --point docs/runs/greedy --point docs/runs/proactive --point docs/runs/robust \
  --point "PPO tracked|docs/runs/tracked@perception.mode=tracked" \
  --point rollout@reward.lambda=0.02 --point rollout@reward.lambda=0.01 \
  --point rollout@reward.lambda=0.0075 --point rollout@reward.lambda=0.005 \
  --point rollout@reward.lambda=0.002 \
  --point clairvoyant@reward.lambda=0.02 --point clairvoyant@reward.lambda=0.005 \
  --point "clairvoyant H=3600|clairvoyant@$full@reward.lambda=0.02" \
  --point "clairvoyant H=3600|clairvoyant@$full@reward.lambda=0.1" \
  --point tree@reward.lambda=0.02 --point "tree K=32|tree@planner.copies=32@reward.lambda=0.02" \
  --point tree-clairvoyant@reward.lambda=0.1 --point tree-clairvoyant@reward.lambda=0.02 \
  --point tree-clairvoyant@reward.lambda=0.005 --point tree-clairvoyant@reward.lambda=0.001 \
  --point tree-clairvoyant@reward.lambda=0 \
  --point "tree-clairvoyant H=60|tree-clairvoyant@planner.horizon_s=60@reward.lambda=0.02" \
  --bound tree-clairvoyant \
  --csv renders/frontier.csv --png renders/frontier.png "$@" | tee renders/frontier.md
# the frontier table into docs/evaluation.md (between its quote markers)
scripts/quote_renders.py docs/evaluation.md
