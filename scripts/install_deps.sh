#!/usr/bin/env bash
# Installs every Debian 12 package kneectl needs to build (g++ and clang), test,
# package (cpack -G DEB: dpkg-dev, file), benchmark, plot and cross-build its
# firmware. Nothing is downloaded at build time.
set -euo pipefail

packages=(
  build-essential clang cmake ninja-build pkg-config
  dpkg-dev file
  libeigen3-dev libxsimd-dev libsundials-dev libyaml-cpp-dev libcli11-dev libnlopt-cxx-dev libceres-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  valgrind hyperfine
  slurm-wlm munge
  python3 python3-dev pybind11-dev python3-numpy python3-scipy python3-matplotlib python3-yaml
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
)

sudo=()
if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${packages[@]}"
