#!/usr/bin/env bash
# Runs every libFuzzer target of build-fuzz for a given time each, one after the other:
#   scripts/run-fuzzers.sh BUILD_DIR SECONDS [TARGET...]
# Each target starts from its committed seeds (fuzz/corpus/<target>, read only) plus the inputs
# found by earlier runs (BUILD_DIR/fuzz-work/<target>, where new inputs go). A crash, a sanitizer
# report, a leak, a timeout (> 10 s per input) or an allocation above 2 GiB stops the run: the
# input is saved as BUILD_DIR/fuzz-work/<target>-crash-*, and the script exits 1 after the rest.
# Prints one line per target: executions, coverage (cov: edges, ft: features), corpus size.
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: run-fuzzers.sh BUILD_DIR SECONDS [TARGET...]}
seconds=${2:?usage: run-fuzzers.sh BUILD_DIR SECONDS [TARGET...]}
shift 2
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for t in fuzz/fuzz_*.cpp; do targets+=("$(basename "$t" .cpp)"); done
fi
work="$build/fuzz-work"
mkdir -p "$work"
failed=0
for t in "${targets[@]}"; do
  bin="$build/fuzz/$t"
  [ -x "$bin" ] || { echo "run-fuzzers: $bin is not built (make fuzz-build)" >&2; exit 2; }
  mkdir -p "$work/$t"
  log="$work/$t.log"
  # -use_value_profile adds comparison operands to the features: reaches number checks sooner.
  if ! "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 -malloc_limit_mb=2048 \
        -use_value_profile=1 -print_final_stats=1 -artifact_prefix="$work/$t-" \
        "$work/$t" "fuzz/corpus/$t" >"$log" 2>&1; then
    failed=1
    echo "run-fuzzers: $t FAILED, see $log; the input is $(ls "$work/$t"-* 2>/dev/null | grep -v '\.log$' | head -1)" >&2
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\)\/.*/\1/p' <<<"$last")
  printf '%-28s %12s execs  cov %6s  ft %7s  corpus %6s\n' "$t" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}"
done
exit $failed
