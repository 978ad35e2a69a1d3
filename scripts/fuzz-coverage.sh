#!/usr/bin/env bash
# Source-based line coverage of each parser's own files, reached by its fuzz target's corpus:
#   scripts/fuzz-coverage.sh COV_BUILD_DIR [TARGET...]
# COV_BUILD_DIR is a build with -DRANGENAV_FUZZ=ON -DRANGENAV_FUZZ_COVERAGE=ON (make
# fuzz-coverage). Each target runs once over every input of its corpus (the committed seeds in
# fuzz/corpus/<target> and the inputs found by earlier runs in build-fuzz/fuzz-work/<target>,
# or $FUZZ_WORK/<target>), without mutating (-runs=0); llvm-profdata merges the profile and
# llvm-cov reports the lines of the target's parser files that ran. Prints one line per target.
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: fuzz-coverage.sh COV_BUILD_DIR [TARGET...]}
shift
work=${FUZZ_WORK:-build-fuzz/fuzz-work}
profdata=$(command -v llvm-profdata-14 || command -v llvm-profdata) || { echo "fuzz-coverage: llvm-profdata not found (scripts/install-deps.sh --fuzz)" >&2; exit 2; }
llvmcov=$(command -v llvm-cov-14 || command -v llvm-cov) || { echo "fuzz-coverage: llvm-cov not found" >&2; exit 2; }
# The files that interpret each target's bytes (a subset of rangenav_parser_sources in fuzz/CMakeLists.txt).
declare -A files=(
  [fuzz_usf]="io/UsfIO.cpp"
  [fuzz_pcd]="io/PcdIO.cpp io/Detail.cpp"
  [fuzz_pgm]="io/PgmIO.cpp mapping/MapIO.cpp"
  [fuzz_model_yaml]="camera/ModelConfig.cpp"
  [fuzz_pipeline_yaml]="pipeline/Pipeline.cpp pipeline/Params.cpp"
  [fuzz_calibration_manifest]="calibration/Manifest.cpp"
  [fuzz_validation_manifest]="calibration/Manifest.cpp"
  [fuzz_target_csv]="calibration/Manifest.cpp calibration/Csv.cpp"
  [fuzz_scene_yaml]="sim/Scene.cpp"
  [fuzz_world_yaml]="navigation/World.cpp"
  [fuzz_ros_map]="mapping/MapIO.cpp navigation/World.cpp"
  [fuzz_movingai_map]="mapping/MapIO.cpp navigation/World.cpp"
)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for t in fuzz/fuzz_*.cpp; do targets+=("$(basename "$t" .cpp)"); done
fi
out="$build/coverage"
mkdir -p "$out"
for t in "${targets[@]}"; do
  bin="$build/fuzz/$t"
  [ -x "$bin" ] || { echo "fuzz-coverage: $bin is not built" >&2; exit 2; }
  rm -f "$out/$t".*.profraw
  dirs=("fuzz/corpus/$t")
  [ -d "$work/$t" ] && dirs+=("$work/$t")
  inputs=$(cat <(find "${dirs[@]}" -type f) | wc -l)
  LLVM_PROFILE_FILE="$out/$t.%p.profraw" "$bin" -runs=0 -timeout=30 -rss_limit_mb=3072 "${dirs[@]}" \
    >"$out/$t.log" 2>&1 || echo "fuzz-coverage: $t failed on an input, see $out/$t.log" >&2
  "$profdata" merge -sparse "$out/$t".*.profraw -o "$out/$t.profdata"
  # Lines covered / instrumented per parser file and in total, as llvm-cov's report counts them
  # (the whole file: a writer beside the parser counts as not covered).
  "$llvmcov" report "$bin" -instr-profile="$out/$t.profdata" >"$out/$t.report" 2>&1
  summary=$(awk -v want="${files[$t]}" '
      BEGIN { n = split(want, w, " "); for (i = 1; i <= n; ++i) keep[w[i]] = 1 }
      NF >= 13 { for (f in keep) if (length($1) >= length(f) && substr($1, length($1) - length(f) + 1) == f) {
                   printf "%s %s (%d/%d)  ", f, $10, $8 - $9, $8; lines += $8; missed += $9 } }
      END { if (lines > 0) printf "total %.1f%% (%d/%d)", 100 * (lines - missed) / lines, lines - missed, lines }' \
      "$out/$t.report")
  printf '%-28s inputs %6s  lines: %s\n' "$t" "$inputs" "$summary"
done
