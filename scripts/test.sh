#!/usr/bin/env bash
# Set-up (packages + build), then the default test suite: the unit tests, then the regression
# check of cycle time and halts against tests/regression/baseline.yaml (tests labelled "slow"
# are left out; run them with: ctest --test-dir build -L slow).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" -L unit -LE slow
ctest --test-dir build --output-on-failure -L regression -LE slow
