#!/usr/bin/env bash
# Installs the Debian packages mrtasim needs to build, test and benchmark
# (clang and libclang-rt-dev: the libFuzzer targets of tests/fuzz; pybind11,
# Python's headers, numpy, pandas, pytest and Boost.Context: the Python
# package; torch: its PyTorch examples; cloudpickle and typing-extensions:
# what the PettingZoo and Gymnasium sources the tests use need).
# Run as root (or with sudo). Every library comes from Debian; nothing is
# downloaded at build time.
set -euo pipefail
packages=(
  cmake ninja-build g++ pkg-config
  libboost-dev libboost-program-options-dev libboost-graph-dev libboost-context-dev
  libboost-mpi-dev libboost-serialization-dev openmpi-bin
  libeigen3-dev libfmt-dev libtomlplusplus-dev
  doctest-dev libbenchmark-dev
  python3-matplotlib chromium
  pybind11-dev python3-dev python3-numpy python3-pandas python3-pytest
  python3-torch python3-cloudpickle python3-typing-extensions
  clang libclang-rt-dev
)
if [ "$(id -u)" -ne 0 ]; then
  exec sudo "$0" "$@"
fi
export DEBIAN_FRONTEND=noninteractive
apt-get -o DPkg::Lock::Timeout=600 update
apt-get -o DPkg::Lock::Timeout=600 install -y --no-install-recommends "${packages[@]}"
