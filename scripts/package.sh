#!/usr/bin/env bash
# The Debian package ftstune_<version>_amd64.deb (cpack -G DEB over cmake/Install.cmake's
# layout under /usr; Depends from the binaries' shared libraries, dpkg-shlibdeps), into
# build/package/. Builds first (scripts/build.sh) unless --no-build.
#   bash scripts/package.sh && sudo apt-get install ./build/package/ftstune_*_amd64.deb
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" != "--no-build" ]; then bash scripts/build.sh; fi
rm -rf build/package
(cd build && cpack -G DEB -B "$PWD/package" >/dev/null)
rm -rf build/package/_CPack_Packages
ls build/package/ftstune_*_amd64.deb
