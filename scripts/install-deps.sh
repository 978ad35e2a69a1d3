#!/usr/bin/env bash
# Installs the Debian 12 packages rangenav needs, only those that are missing.
# Runs apt-get as root, or through sudo when available. With --fuzz: also what `make fuzz`
# needs (clang, and libFuzzer + the sanitizer runtimes: libclang-rt-14-dev, which clang's
# -fsanitize=fuzzer links; libfuzzer-14-dev is the stand-alone libFuzzer library; llvm-14 has
# llvm-profdata and llvm-cov for `make fuzz-coverage`).
set -euo pipefail
PKGS=(build-essential cmake pkg-config libpcl-dev libyaml-cpp-dev nlohmann-json3-dev libssl-dev libxxhash-dev libcli11-dev
      libgtest-dev libbenchmark-dev liboctomap-dev libtbb-dev libspdlog-dev libeigen3-dev
      xvfb xauth parallel ccache)
if [ "${1:-}" = "--fuzz" ]; then
  PKGS+=(clang libclang-rt-14-dev libfuzzer-14-dev llvm-14)
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "rangenav: installing missing packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "rangenav: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
