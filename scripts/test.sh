#!/usr/bin/env bash
# Set-up (packages + build), then the default test suite (tests labelled "slow" are left out;
# run them with: ctest --test-dir build -L slow).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE slow
