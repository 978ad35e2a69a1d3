#!/usr/bin/env bash
# Installs the build into a temporary prefix and runs the installed program from another folder,
# as a user who did `cmake --install` would: navigate-suite must find the installed worlds and
# demo must run with no checkout in sight.
set -euo pipefail
build_dir=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >"$tmp/install.log"
bin="$tmp/prefix/bin/rangenav"
test -x "$bin" || { echo "install_test: $bin missing"; exit 1; }
for sub in models scenes worlds pipelines robots; do
  test -d "$tmp/prefix/share/rangenav/$sub" || { echo "install_test: share/rangenav/$sub missing"; exit 1; }
done
mkdir "$tmp/elsewhere"
cd "$tmp/elsewhere"
unset RANGENAV_DATA_DIR RANGENAV_SOURCE_DIR
"$bin" navigate-suite --random 1 --seed 3 --planners sensor-aware --out suite >"$tmp/suite.log"
grep -q '"scenario"' suite/suite.json
# The named worlds of the installed share/rangenav/worlds ran, not only the random one.
for w in "$tmp"/prefix/share/rangenav/worlds/*.yaml; do
  case "$w" in *.scene.yaml) continue ;; esac
  name=$(sed -n 's/^name: *//p' "$w" | head -n1 | tr -d '"')
  [ -z "$name" ] && continue
  grep -q "$name" suite/suite.json || { echo "install_test: world '$name' did not run"; exit 1; }
done
"$bin" demo --out out >"$tmp/demo.log"
for f in room.range room.pcd room.truth.pcd summary.json; do
  test -s "out/$f" || { echo "install_test: demo did not write out/$f"; exit 1; }
done
# A pipeline from the installed share folder runs too.
"$bin" simulate --scene calibration-room -o room.range >/dev/null
"$bin" run --validate "$tmp/prefix/share/rangenav/pipelines/range-planes.yaml" room.range >/dev/null
echo "install_test: ok"
