#!/usr/bin/env bash
# Installs the Debian packages regbench needs. Idempotent: when every package is present it only
# checks (well under a second); otherwise it runs apt-get update once and installs what is missing.
set -euo pipefail
packages=(build-essential cmake libeigen3-dev libceres-dev libnlopt-cxx-dev nlohmann-json3-dev
  libgeographiclib-dev libgtest-dev libbenchmark-dev libpagmo-dev python3-matplotlib python3-numpy
  libopenmpi-dev openmpi-bin pybind11-dev python3-dev python3-pandas python3-pytest tshark)
# --fuzz (scripts/fuzz.sh only): clang and its libFuzzer/sanitizer runtimes, not needed otherwise.
if [ "${1:-}" = "--fuzz" ]; then packages+=(clang libclang-rt-14-dev); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
