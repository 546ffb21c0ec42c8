# Regression baseline: expected means over fixed seeds. Checked by `ctest -L regression`
# (hrc_eval --baseline THIS_FILE); after an intended change, re-bless with
#   build/hrc_eval --baseline tests/regression/kitting.yaml --bless --set env.cell=configs/cells/kitting.yaml
# A metric fails when |now - baseline| > max(abs, rel * |baseline|).
cell: kitting
seed: 2000000
episodes: 10
tolerance:
  cycle_time_min: {abs: 0.3, rel: 0.02}
  halts: {abs: 0.5, rel: 0.1}
  success_rate: {abs: 0.1, rel: 0}
entries:
  - policy: ../../docs/runs/kitting
    physics: kinematic
    cycle_time_min: 7.47213
    halts: 0.1
    success_rate: 1
  - policy: greedy
    physics: kinematic
    cycle_time_min: 7.75447
    halts: 5.3
    success_rate: 1
  - policy: proactive-rule
    physics: kinematic
    cycle_time_min: 10.4406
    halts: 0.7
    success_rate: 1
