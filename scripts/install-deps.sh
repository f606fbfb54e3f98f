#!/usr/bin/env bash
# Installs every Debian 12 package ftstune needs (the list in cmake/Dependencies.cmake),
# only those missing. Runs apt-get as root, or through sudo.
set -euo pipefail
packages=(build-essential cmake ccache pkg-config dpkg-dev libeigen3-dev libceres-dev libnlopt-cxx-dev
          libsundials-dev catch2 libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libmpfi-dev libmpfr-dev gnuplot-nox
          python3  # python3: the CLI test parses the report's SVGs and CSVs
          libboost-dev libopenmpi-dev openmpi-bin  # campaigns: Boost.Math (Clopper–Pearson), MPI and mpirun
          python3-dev pybind11-dev python3-numpy python3-pytest python3-matplotlib)
# pkg-config, dpkg-dev: the install test (pkg-config ftstune) and the Debian package (dpkg-shlibdeps)
# python3-dev, pybind11-dev, python3-numpy: the Python module (python/); python3-pytest,
# python3-matplotlib: its tests and example
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "ftstune: all dependencies are installed"
  exit 0
fi
echo "ftstune: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
