#!/usr/bin/env bash
# Regenerates everything in renders/ from the committed runs in docs/runs/ (needs a build:
# scripts/setup.sh), except the frontier (scripts/frontier.sh, about 110 minutes) and the
# planner rows of Table 1 (scripts/table1.sh --rows rollout,tree; they do not read the committed
# runs and are kept from their last run), then copies the generated tables into the docs
# (scripts/quote_renders.py). About 12 minutes on 2 cores for the renders and sweeps, plus
# Table 1's learned and heuristic rows (scripts/table1.sh --rows fast: 106 minutes measured at
# nice 19 beside a compile on the 2 cores, less on an idle machine).
set -euo pipefail
cd "$(dirname "$0")/.."
b=build
mkdir -p renders

# a minute of video: the trained proactive policy, 4x speed, first 4 simulated minutes
$b/hrc_render --policy docs/runs/proactive --seed 1000000 --speed 4 --max-seconds 240 \
  --out renders/proactive_episode.mp4 --timeline renders/proactive_timeline.png
ffmpeg -v error -y -ss 40 -i renders/proactive_episode.mp4 -frames:v 1 renders/proactive_frame.png
# the deployable policy (tracked perception) on the same seed: the overlay shows the goal
# filter's belief (bars at the zones, the two likeliest as text) next to the true target (ring)
$b/hrc_render --policy docs/runs/deployable --set perception.mode=tracked --seed 1000000 \
  --speed 4 --max-seconds 240 --out renders/deployable_episode.mp4
ffmpeg -v error -y -ss 40 -i renders/deployable_episode.mp4 -frames:v 1 renders/deployable_frame.png
# the same seed under the greedy heuristic, for comparison
$b/hrc_render --policy greedy --seed 1000000 --timeline renders/greedy_timeline.png

# learning curves of the committed runs
$b/hrc_render --curves docs/runs/proactive docs/runs/greedy docs/runs/robust \
  --curves-out renders/learning_curves.png

# SSM trade-offs: a stricter assumed human speed, and a wider slowing band
$b/hrc_sweep --policy greedy --policy proactive-rule --policy docs/runs/proactive \
  --policy docs/runs/robust --sweep ssm.v_human=1.0:2.4:0.2 --episodes 20 --seed 1000000 \
  --csv renders/sweep_v_human.csv --png renders/tradeoff_v_human.png > renders/sweep_v_human.md
$b/hrc_sweep --policy greedy --policy proactive-rule --policy docs/runs/proactive \
  --policy docs/runs/robust --sweep ssm.slow_margin=0.05:0.95:0.1 --episodes 20 --seed 1000000 \
  --csv renders/sweep_slow_margin.csv --png renders/tradeoff_slow_margin.png \
  > renders/sweep_slow_margin.md

# SSM commissioning (docs/ssm.md): the stopping table of the default arm and payloads, and the
# speed-dependent SSM swept over the robot's speed limits (and the same under the constant S_p),
# the reaction time, the stop ramp and the slowing margin, and over the speed limits with the
# commissioned table
$b/hrc_commission --config configs/commission.yaml --csv configs/stopping/default.csv \
  --md renders/stopping_table.md --png renders/stopping_table.png > /dev/null
ssm_sweep() {
  local name=$1
  shift
  $b/hrc_sweep --policy greedy --policy proactive-rule --policy docs/runs/proactive "$@" \
    --episodes 50 --seed 1000 --csv renders/$name.csv --png renders/$name.png > renders/$name.md
}
ssm_sweep ssm_speed_limits --set ssm.model=iso15066_speed \
  --sweep robot.joint_vmax=0.8:1.6:0.4 --sweep robot.rail_vmax=0.5:1.0:0.25
ssm_sweep ssm_speed_limits_constant --sweep robot.joint_vmax=0.8:1.6:0.4 \
  --sweep robot.rail_vmax=0.5:1.0:0.25
ssm_sweep ssm_t_reaction --set ssm.model=iso15066_speed --sweep ssm.t_reaction=0.05:0.25:0.05
ssm_sweep ssm_t_stop --set ssm.model=iso15066_speed --sweep ssm.t_stop=0.15:0.55:0.1
ssm_sweep ssm_slow_margin --set ssm.model=iso15066_speed --sweep ssm.slow_margin=0.15:0.75:0.2
ssm_sweep ssm_commissioned_speed_limits --config configs/commission.yaml \
  --sweep robot.joint_vmax=0.8:1.6:0.4 --sweep robot.rail_vmax=0.5:1.0:0.25
$b/hrc_sweep --config configs/commission.yaml --policy docs/runs/commissioned \
  --sweep robot.joint_vmax=0.8:1.6:0.4 --sweep robot.rail_vmax=0.5:1.0:0.25 --episodes 50 \
  --seed 1000 --csv renders/ssm_commissioned_policy_speed_limits.csv \
  > renders/ssm_commissioned_policy_speed_limits.md
# the summary of the sweeps above that docs/ssm.md quotes (reads their tables, runs nothing)
scripts/ssm_summary.py

# goal inference of the tracked policy on Table 1's seeds, and how it degrades with the tracker
$b/hrc_eval --policy docs/runs/tracked --set perception.mode=tracked --episodes 20 \
  --seed 1000000 --intent-png renders/intent_accuracy.png > renders/intent_accuracy.md
# the goal filter's calibration (reliability, arrival and leaving against what happened), and
# the leave models under the robust recipe's randomized operators (docs/perception.md)
$b/hrc_eval --policy docs/runs/tracked --set perception.mode=tracked --episodes 20 \
  --seed 1000000 --calibration-png renders/calibration_mean.png > renders/calibration_mean.md
for leave in conditional adaptive; do
  $b/hrc_eval --policy greedy --episodes 20 --seed 1000000 --config configs/train_robust.yaml \
    --set perception.mode=tracked perception.intent_leave_model=$leave env.physics=kinematic \
    --calibration-png renders/calibration_robust_$leave.png > renders/calibration_robust_$leave.md
done
$b/hrc_sweep --policy docs/runs/tracked --set perception.mode=tracked \
  --sweep perception.noise_std=0:0.2:0.05 --episodes 20 --seed 1000000 \
  --csv renders/sweep_tracker_noise.csv > renders/sweep_tracker_noise.md
$b/hrc_sweep --policy docs/runs/tracked --set perception.mode=tracked \
  --sweep perception.latency_s=0:0.5:0.1 --episodes 20 --seed 1000000 \
  --csv renders/sweep_tracker_latency.csv > renders/sweep_tracker_latency.md
# the deployable recipe's runs on Table 1 against the oracle policies and the bound (the rows
# are the notebook's measured figures, docs/experiments.md; the runs are not committed)
$b/hrc_frontier --replot renders/deployable_frontier.csv --png renders/deployable_frontier.png \
  --bound tree-clairvoyant > renders/deployable_frontier.md
# Table 1 and its variants (renders/table1*.md, baselines.md, ssm_table1.md): the learned
# policies' and the heuristics' rows; the planner rows are kept from renders/table1.rows.tsv
BIN=$b scripts/table1.sh --rows fast
# the generated tables into README.md and docs/*.md (between their quote markers)
scripts/quote_renders.py
ls -la renders
