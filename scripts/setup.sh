#!/usr/bin/env bash
# Installs the Debian 12 packages pnmpc needs, only those that are missing.
set -euo pipefail
# clang and libclang-rt-14-dev (libclang_rt.fuzzer, asan, ubsan): the fuzz targets (scripts/fuzz.sh).
pkgs=(g++ make cmake ninja-build pkg-config clang-format clang libclang-rt-14-dev
      libeigen3-dev libopencv-dev libopencv-contrib-dev libgtest-dev libbenchmark-dev
      libyaml-cpp-dev nlohmann-json3-dev coinor-libipopt-dev python3-matplotlib)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "pnmpc setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
