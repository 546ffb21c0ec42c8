#!/usr/bin/env bash
# The README's test command: set-up (packages + build), then the unit tests, then the regression
# check of cycle time and halts against tests/regression/baseline.yaml (about 10 minutes on
# 2 cores after the build). Tests labelled "slow" are left out (ctest --test-dir build -L slow);
# the sanitizer runs are scripts/sanitize.sh (CI, .ci/run, runs both).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" -L unit -LE slow
ctest --test-dir build --output-on-failure -L regression -LE slow
