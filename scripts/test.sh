#!/usr/bin/env bash
# Set-up (packages + build), then the default test suite: the unit tests, then the regression
# check of cycle time and halts against tests/regression/baseline.yaml, then the unit tests under
# the sanitizers (tests labelled "slow" are left out; run them with: ctest --test-dir build -L slow).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" -L unit -LE slow
ctest --test-dir build --output-on-failure -L regression -LE slow
# the unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer and ThreadSanitizer
# (two more builds, ~20 minutes on 2 cores; HRC_SKIP_SANITIZE=1 leaves them out)
if [ "${HRC_SKIP_SANITIZE:-0}" != "1" ]; then
  scripts/sanitize.sh all
fi
