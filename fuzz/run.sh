#!/bin/sh
# Builds the libFuzzer targets (preset `fuzz`, clang++-14) and runs each for a bounded time on
# its checked-in seed corpus (fuzz/corpus/<target>/). Exit status 0: no finding; 1: a target
# crashed, leaked, hung (-timeout), ran out of memory (-rss_limit_mb / -malloc_limit_mb) or threw
# something other than slmsim::Error. The reproducer is left in build/fuzz/artifacts/.
#
#   fuzz/run.sh                       every target, FUZZ_SECONDS (default 60) each
#   FUZZ_SECONDS=300 fuzz/run.sh scan_path particle_file
#   FUZZ_JOBS=2 fuzz/run.sh           build parallelism (default: nproc)
# New corpus entries go to build/fuzz/corpus/<target>/ (not into the repository); merge
# interesting ones by hand with `-merge=1`.
set -eu
cd "$(dirname "$0")/.."
SECONDS_EACH=${FUZZ_SECONDS:-60}
JOBS=${FUZZ_JOBS:-$(nproc)}
TARGETS=${*:-scenario scan_path particle_file}

cmake --preset fuzz >/dev/null
cmake --build build/fuzz -j "$JOBS" --target fuzz_targets

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$(pwd)/fuzz/ubsan.supp}"
status=0
for t in $TARGETS; do
  case $t in
    scenario) max_len=16384 ;;
    *) max_len=4096 ;;
  esac
  work=build/fuzz/corpus/$t
  artifacts=build/fuzz/artifacts/$t
  mkdir -p "$work" "$artifacts"
  dict=""
  [ -f "fuzz/$t.dict" ] && dict="-dict=fuzz/$t.dict"
  echo "== fuzz_$t: ${SECONDS_EACH} s, corpus fuzz/corpus/$t + $work"
  # shellcheck disable=SC2086
  if ! build/fuzz/fuzz/fuzz_$t "$work" "fuzz/corpus/$t" $dict \
      -max_total_time="$SECONDS_EACH" -timeout=5 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
      -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$artifacts/" 2>"build/fuzz/$t.log"; then
    echo "fuzz_$t: FINDING (see build/fuzz/$t.log and $artifacts/)" >&2
    tail -n 40 "build/fuzz/$t.log" >&2
    status=1
  else
    grep -E "^stat::(number_of_executed_units|peak_rss_mb)|^#[0-9]+.*DONE" "build/fuzz/$t.log" || true
  fi
done
exit $status
