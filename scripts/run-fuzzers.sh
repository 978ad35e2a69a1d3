#!/usr/bin/env bash
# Runs every libFuzzer target of build-fuzz for a given time each, one after the other:
#   scripts/run-fuzzers.sh BUILD_DIR SECONDS [TARGET...]
# FUZZ_RUNS=N also stops each target after N executions (libFuzzer -runs), whichever comes first:
# a campaign that aims at a number of executions per target gives SECONDS as the upper bound.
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
# Per target: -max_len, the largest input libFuzzer makes (the seeds are 23 B - 7.6 KB; a longer
# input mostly repeats what a shorter one reaches, and every byte costs parser time).
# -use_value_profile (comparison operands as features) is off: measured on this machine it cost
# 10-35 % of the executions (libFuzzer's feature bookkeeping, InputCorpus::UpdateFeatureFrequency)
# for the same edge coverage (cov) in 12-s runs from the seeds; FUZZ_VALUE_PROFILE=1 turns it on for every target.
# ASAN_OPTIONS malloc_context_size=5 (default 30): ASan unwinds and stores the stack of every
# malloc, 10-15 % of the time of the YAML targets; a report keeps the full stack of the bad access,
# and re-running the saved input by hand (ASAN_OPTIONS unset) shows the full allocation stack.
target_options() {
  local len
  case "$1" in
    fuzz_target_csv|fuzz_model_yaml) len=1024 ;;
    fuzz_pcd|fuzz_pipeline_yaml) len=4096 ;;
    fuzz_scene_yaml) len=8192 ;;  # a shipped scene seed is 7.6 KB
    *) len=2048 ;;
  esac
  echo "-max_len=$len -use_value_profile=${FUZZ_VALUE_PROFILE:-0}${FUZZ_RUNS:+ -runs=$FUZZ_RUNS}"
}
work="$build/fuzz-work"
mkdir -p "$work"
failed=0
for t in "${targets[@]}"; do
  bin="$build/fuzz/$t"
  [ -x "$bin" ] || { echo "run-fuzzers: $bin is not built (make fuzz-build)" >&2; exit 2; }
  mkdir -p "$work/$t"
  log="$work/$t.log"
  # shellcheck disable=SC2046
  if ! env ASAN_OPTIONS="${ASAN_OPTIONS:-malloc_context_size=5}" \
        "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 -malloc_limit_mb=2048 \
        $(target_options "$t") -print_final_stats=1 -artifact_prefix="$work/$t-" \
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
