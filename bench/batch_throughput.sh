#!/bin/bash
# Batch throughput (files per second) with -j 1 and -j 2 on the same 512 x 512 range images, and
# the per-stage time breakdown from the manifests (docs/batch.md).
#   bench/batch_throughput.sh [BUILD_DIR=build] [N_IMAGES=16] [WORK_DIR=/tmp/rangenav-batch-bench]
# PIPE=... picks another pipeline (default configs/pipelines/range-planes.yaml).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build}/apps/rangenav
N=${2:-16}
WORK=${3:-/tmp/rangenav-batch-bench}
PIPE=${PIPE:-configs/pipelines/range-planes.yaml}
command -v jq >/dev/null || { echo "batch_throughput.sh: needs jq (apt-get install jq)" >&2; exit 2; }

rm -rf "$WORK"
mkdir -p "$WORK/in"
for ((i = 0; i < N; i++)); do
  f=$(printf '%s/in/scan%03d.range' "$WORK" "$i")
  "$BIN" simulate --scene calibration-room -o "$f" --noise-m 0.002 --seed $((i + 1)) >/dev/null
done
echo "pipeline $PIPE, $N range images of $(head -c 200 "$WORK/in/scan000.range" | grep -a -m1 -o 'rows: *[0-9]*' | tr -dc 0-9) rows, $(nproc) cores"

for j in 1 2; do
  "$BIN" batch "$PIPE" --inputs "$WORK/in/*.range" --out "$WORK/out-j$j" -j "$j" 2>/dev/null >/dev/null
  jq -r --arg j "$j" '"-j \($j): \(.counts.ok) ok, \(.counts.failed) failed in \(.seconds * 100 | round / 100) s = \(.files_per_second * 100 | round / 100) files/s"' \
    "$WORK/out-j$j/batch-manifest.json"
done
for j in 1 2; do
  echo "per-stage mean time per file [s], -j $j:"
  jq -r '.stage_totals[] | "  \(.tag) (\(.type)): \(.seconds_mean * 1000 | round / 1000)"' "$WORK/out-j$j/batch-manifest.json"
done
