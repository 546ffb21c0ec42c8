#!/usr/bin/env bash
# Compares two builds' per-episode results byte for byte: every baseline, planner and committed
# run on fixed seeds, in both fidelity modes and under the commissioned config, each row's
# `hrc_eval --csv` from OLD and NEW `cmp`-ed. A refactor that must not change results (issue 38:
# the palletizing cell as data) passes when every row prints "same".
#
# Usage: scripts/compare_builds.sh OLD_BUILD NEW_BUILD [EPISODES] [--fast]
#   EPISODES per row (default 8, seeds from 1000000); --fast skips the tree planners.
# Exit 1 if any row differs. Outputs stay in ${OUT:-/tmp/compare_builds}.
set -euo pipefail
cd "$(dirname "$0")/.."
old=${1:?OLD_BUILD}; new=${2:?NEW_BUILD}; episodes=${3:-8}; fast=${4:-}
out=${OUT:-/tmp/compare_builds}
mkdir -p "$out"
# id|policy|settings
rows() {
  cat <<'ROWS'
greedy|greedy|
rule|proactive-rule|
random|random|
proactive|docs/runs/proactive|
ppo_greedy|docs/runs/greedy|
robust|docs/runs/robust|
seed|docs/runs/seed|--set perception.mode=seed
tracked|docs/runs/tracked|--set perception.mode=tracked
deployable|docs/runs/deployable|--set perception.mode=tracked
commissioned|docs/runs/commissioned|--config configs/commission.yaml
greedy_commissioned|greedy|--config configs/commission.yaml
rule_speed|proactive-rule|--set ssm.model=iso15066_speed
greedy_zones|greedy|--set ssm.model=zones
rollout|rollout|--set reward.lambda=0.02
belief|belief|--set perception.mode=tracked
ROWS
  if [ "$fast" != "--fast" ]; then
    cat <<'ROWS'
tree|tree|--set reward.lambda=0.02
tree_clairvoyant|tree-clairvoyant|--set reward.lambda=0.02
tree_untimed|tree-untimed|--set reward.lambda=0.02 --set perception.mode=tracked
ROWS
  fi
}
failed=0
while IFS='|' read -r id policy settings; do
  for mode in kinematic dynamic; do
    n=$episodes
    case $id in tree*|rollout|belief) [ "$mode" = dynamic ] && n=$(( (episodes + 1) / 2 )) ;; esac
    for build in "$old" "$new"; do
      tag=$(basename "$build")
      # shellcheck disable=SC2086
      "$build/hrc_eval" --policy "$policy" --episodes "$n" --seed 1000000 --threads 2 \
        --set env.physics="$mode" $settings --csv "$out/$id.$mode.$tag.csv" > /dev/null
    done
    if cmp -s "$out/$id.$mode.$(basename "$old").csv" "$out/$id.$mode.$(basename "$new").csv"; then
      echo "same    $id $mode ($n episodes)"
    else
      echo "DIFFER  $id $mode ($n episodes)"
      failed=1
    fi
  done
done < <(rows)
exit $failed
