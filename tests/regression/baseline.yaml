# Regression baseline: expected means over fixed seeds. Checked by `ctest -L regression`
# (hrc_eval --baseline THIS_FILE); after an intended change, re-bless with
#   build/hrc_eval --baseline tests/regression/baseline.yaml --bless
# A metric fails when |now - baseline| > max(abs, rel * |baseline|).
seed: 2000000
episodes: 10
tolerance:
  cycle_time_min: {abs: 0.3, rel: 0.02}
  halts: {abs: 0.5, rel: 0.1}
  success_rate: {abs: 0.1, rel: 0}
entries:
  - policy: ../../docs/runs/proactive
    physics: kinematic
    cycle_time_min: 26.6286
    halts: 0.4
    success_rate: 1
  - policy: ../../docs/runs/proactive
    physics: dynamic
    cycle_time_min: 26.6286
    halts: 0.4
    success_rate: 1
  - policy: greedy
    physics: kinematic
    cycle_time_min: 25.8292
    halts: 16.3
    success_rate: 1
  - policy: greedy
    physics: dynamic
    cycle_time_min: 25.8292
    halts: 16.3
    success_rate: 1
