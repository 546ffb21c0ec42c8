#!/usr/bin/env bash
# Builds HRC Twin with sanitizers and runs the unit tests under them (labels `regression` and
# `slow` are left out).
#
#   scripts/sanitize.sh [asan|tsan|all]     (default: all)
#
#   asan: AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer) into build-asan/,
#         every unit test (label `unit` or `unit-threads`)
#   tsan: ThreadSanitizer into build-tsan/, the tests that run threads (label `unit-threads`,
#         listed in tests/CMakeLists.txt): data races need threads, and the refusals of bad
#         input that make up most of the rest are checked for memory errors by the asan run
#
# The two builds run one after the other, never at once (each is a full build: libtorch headers
# cost ~40 s per translation unit). The apps tests run the built binaries, so the apps are
# sanitized too. ASan/LSan/TSan reports go to log files below <build>/sanitizer-logs/ (also the
# ones of child processes whose output a test captures, and of the gtest discovery run at build
# time), UBSan's to the tests' output; the script prints them and fails if there is any,
# besides failing on any failed test. A source edited while the build runs (someone else at
# work in the tree) makes it build again before testing.
# Uninstrumented system libraries (so far only Mesa's libOSMesa) are kept quiet by the
# suppression files in scripts/sanitizers/ (each entry says why it is not our code); reports in
# our code (src/, include/, apps/, tests/) are never suppressed.
#
# Needs the packages of scripts/setup.sh (it does not run apt). Environment:
#   SANITIZE_JOBS   build and test parallelism (default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

mode="${1:-all}"
case "$mode" in
  asan | tsan | all) ;;
  -h | --help)
    awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"
    exit 0
    ;;
  *)
    echo "usage: $0 [asan|tsan|all]" >&2
    exit 2
    ;;
esac
jobs="${SANITIZE_JOBS:-2}"
ulimit -c 0  # no core files from aborting sanitizers
supp="$root/scripts/sanitizers"

# compiler and linker flags of each build (GCC 12, libasan8/libubsan1/libtsan2)
common_flags="-g -fno-omit-frame-pointer"
asan_flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined $common_flags"
tsan_flags="-fsanitize=thread $common_flags"

# wall time of each phase, printed as it ends and again in the summary
summary=()
failed=0
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
record() {  # record NAME START STATUS
  local line
  line="$(printf '%-12s %8s s  %s' "$1" "$(elapsed "$2")" "$3")"
  echo "== $line"
  summary+=("$line")
}

# prints every sanitizer report written below $1 (and UBSan's in ctest log $2, if given);
# returns 1 if there is one
check_logs() {
  local dir="$1" ctest_log="${2:-}" found=0 f
  for f in "$dir"/*; do
    [ -s "$f" ] || continue
    found=1
    echo "---- sanitizer report: ${f#"$root"/}"
    cat "$f"
  done
  if [ -n "$ctest_log" ] && [ -f "$ctest_log" ] && grep -q "runtime error: " "$ctest_log"; then
    found=1
    echo "---- UBSan reports in ${ctest_log#"$root"/}:"
    grep -A 24 "runtime error: " "$ctest_log"
  fi
  return $((found ? 1 : 0))
}

# our sources newer than file $1
changed_since() {
  find "$root/src" "$root/include" "$root/apps" "$root/tests" "$root/configs" "$root/mjcf" \
    "$root/CMakeLists.txt" -newer "$1" -type f 2>/dev/null | sed "s|^$root/||"
}

run_sanitizer() {  # run_sanitizer NAME FLAGS
  local name="$1" flags="$2"
  local build="$root/build-$name"
  local logs="$build/sanitizer-logs"
  local t status

  # runtime options, set for the build too: gtest_discover_tests runs the test binaries then
  local log="log_path=$logs/$name:log_exe_name=1"
  if [ "$name" = asan ]; then
    export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:print_stacktrace=1:detect_leaks=1"
    ASAN_OPTIONS+=":detect_stack_use_after_return=1:check_initialization_order=1"
    ASAN_OPTIONS+=":strict_string_checks=1:$log"
    # GCC's libubsan ignores log_path next to libasan: its reports go to stderr, and it aborts
    # (so that a test that expects an app to fail still sees a crash, not an ordinary exit 1);
    # the script finds them in ctest's log (Testing/Temporary/LastTest.log)
    export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1"
    export LSAN_OPTIONS="print_suppressions=0"
    if [ -f "$supp/lsan.supp" ]; then LSAN_OPTIONS+=":suppressions=$supp/lsan.supp"; fi
    unset TSAN_OPTIONS
  else
    # die_after_fork=0: a rank that does not host the rendezvous store probes it in a forked
    # child whose store client starts a thread (distributed_test runs ranks as threads)
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:die_after_fork=0"
    TSAN_OPTIONS+=":print_suppressions=0:$log"
    if [ -f "$supp/tsan.supp" ]; then TSAN_OPTIONS+=":suppressions=$supp/tsan.supp"; fi
    unset ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS
  fi
  mkdir -p "$logs"
  rm -f "$logs"/*

  # (the Python module is left out: an instrumented extension needs the sanitizer's runtime
  # preloaded into the interpreter; scripts/test.sh tests it)
  echo "== $name: configure + build into ${build#"$root"/} (-j$jobs)"
  t="$(now)"
  status=ok
  if ! cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
      -DCMAKE_SHARED_LINKER_FLAGS="$flags" -DCMAKE_MODULE_LINKER_FLAGS="$flags" \
      -DHRC_BUILD_PYTHON=OFF; then
    status=FAILED
  else
    # a source edited while the build ran leaves objects built against two versions of a
    # header (an ODR mismatch that sanitizers then report as memory errors): build again until
    # no source is newer than the build's start
    local stamp="$build/.sanitize-build-start" round
    for round in 1 2 3 4; do
      touch "$stamp"
      if ! cmake --build "$build" -j"$jobs"; then
        status=FAILED
        break
      fi
      if [ -z "$(changed_since "$stamp")" ]; then break; fi
      echo "== $name: sources changed during the build:" $(changed_since "$stamp")
      if [ "$round" = 4 ]; then status="FAILED (sources keep changing during the build)"; fi
    done
  fi
  if ! check_logs "$logs"; then status="FAILED (sanitizer report during the build)"; fi
  record "$name build" "$t" "$status"
  if [ "$status" != ok ]; then
    failed=1
    return 0
  fi

  echo "== $name: unit tests"
  rm -f "$logs"/* "$build/Testing/Temporary/LastTest.log"
  t="$(now)"
  status=ok
  local labels=unit
  if [ "$name" = tsan ]; then labels=unit-threads; fi
  if ! ctest --test-dir "$build" -L "$labels" -LE 'slow|regression' --output-on-failure \
      -j"$jobs"; then
    status="FAILED (tests)"
  fi
  if ! check_logs "$logs" "$build/Testing/Temporary/LastTest.log"; then
    if [ "$status" = ok ]; then status="FAILED (sanitizer reports)"
    else status="FAILED (tests, sanitizer reports)"; fi
  fi
  record "$name test" "$t" "$status"
  [ "$status" = ok ] || failed=1
}

total="$(now)"
if [ "$mode" = asan ] || [ "$mode" = all ]; then run_sanitizer asan "$asan_flags"; fi
if [ "$mode" = tsan ] || [ "$mode" = all ]; then run_sanitizer tsan "$tsan_flags"; fi
record total "$total" "$([ "$failed" = 0 ] && echo ok || echo FAILED)"

echo
echo "== summary (wall time)"
printf '   %s\n' "${summary[@]}"
exit "$failed"
