#!/usr/bin/env bash
# The system installs, as root (CI): `cmake --install build` to /usr/local, then the Debian
# package (scripts/package.sh) with apt-get; each checked from a clean environment with no
# LD_LIBRARY_PATH or PYTHONPATH (ftstune --version, reproduce, simulate, import ftstune, an
# embedding example against the system's ftstune) and removed again. Needs a built build/.
#   sudo bash scripts/check-install.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "check-install: FAIL: $*"; exit 1; }
clean() { (cd "$T" && env -i PATH=/usr/local/bin:/usr/bin:/bin HOME="$T" "$@"); }
py_check="import ftstune; p = ftstune.load(); tr = ftstune.simulate(p)
f, tau = ftstune.Controller(p).step(0, tr.b[0], tr.v[0], tr.R[0], tr.Omega[0]); assert f == tr.f[0]
print(ftstune.__file__)"
example() {  # PREFIX_PATH: the C++ example built with find_package(ftstune) (no CMAKE_PREFIX_PATH under /usr)
  rm -rf "$T/ex"
  clean cmake -S "$SRC/examples/embed/cpp" -B "$T/ex" "$@" >/dev/null && clean cmake --build "$T/ex" >/dev/null ||
    fail "examples/embed/cpp against the installed ftstune"
  clean "$T/ex/fly_cpp" | grep -q "final position error" || fail "fly_cpp"
}

echo "== cmake --install build (/usr/local)"
$SUDO cmake --install build >/dev/null
$SUDO ldconfig  # /usr/local/lib/libftstune.so.0 into the loader's cache
clean ftstune --version | grep -q . || fail "/usr/local/bin/ftstune --version"
[ "$(clean sh -c 'command -v ftstune')" = /usr/local/bin/ftstune ] || fail "ftstune is not /usr/local/bin/ftstune"
clean ftstune reproduce --out "$T/rep" >/dev/null 2>&1 || fail "ftstune reproduce from /usr/local"
[ -f "$T/rep/report.md" ] || fail "reproduce wrote no report.md"
clean /usr/bin/python3 -c "$py_check" | grep -q "^/usr/local/lib/python3/dist-packages/" || fail "import ftstune from /usr/local"
example -DCMAKE_PREFIX_PATH=/usr/local
$SUDO xargs rm -f <build/install_manifest.txt
xargs -n1 dirname <build/install_manifest.txt | sort -ru | $SUDO xargs rmdir -p --ignore-fail-on-non-empty 2>/dev/null || true
$SUDO ldconfig
[ ! -e /usr/local/bin/ftstune ] || fail "uninstall"
echo "/usr/local: ftstune, reproduce, the Python module and the C++ example work; removed"

echo "== the Debian package"
bash scripts/package.sh --no-build >/dev/null
deb=$(ls "$PWD"/build/package/ftstune_*_amd64.deb)
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$deb" >/dev/null
clean /usr/bin/ftstune --version | grep -q . || fail "/usr/bin/ftstune --version"
clean /usr/bin/ftstune simulate --out "$T/sim" /usr/share/ftstune/problems/paper-helix.toml >/dev/null || fail "ftstune simulate"
clean /usr/bin/python3 -c "$py_check" | grep -q "^/usr/lib/python3/dist-packages/" || fail "import ftstune from the package"
clean pkg-config --libs ftstune | grep -q -- -lftstune || fail "pkg-config ftstune"
example
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get purge -y -qq ftstune >/dev/null
[ ! -e /usr/bin/ftstune ] || fail "apt-get purge"
echo "$(basename "$deb"): installs, runs (ftstune simulate, import ftstune, pkg-config, the C++ example) and is removed"
