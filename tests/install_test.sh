#!/usr/bin/env bash
# cmake --install into a scratch prefix, then everything from there in a clean environment
# (env -i PATH=/usr/bin:/bin: no LD_LIBRARY_PATH, no PYTHONPATH but the one named): the
# executable and its data, the Python module (and its .pth), both embedding examples built with
# find_package(ftstune), the C example built with pkg-config, and the prefix moved elsewhere.
#   install_test.sh BUILD_DIR SOURCE_DIR PYTHON_MODULE(ON|OFF) PYTHON
set -euo pipefail
BUILD=$1 SRC=$2 WITH_PY=$3 PY=${4:-/usr/bin/python3}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
P=$T/prefix
cmake --install "$BUILD" --prefix "$P" >"$T/install.log" || { cat "$T/install.log"; fail "cmake --install"; }
clean() { env -i PATH=/usr/bin:/bin HOME="$T" "$@"; }

# nothing installed points back into the build or source tree
for f in "$P"/bin/ftstune "$P"/lib/libftstune.so "$P"/lib/ftstune/*.so "$P"/lib/python3/dist-packages/*.so; do
  [ -e "$f" ] || continue
  rp=$(readelf -d "$f" | sed -n 's/.*R\(UN\)\?PATH.*\[\(.*\)\]/\2/p')
  case "$rp" in "" | '$ORIGIN'*) ;; *) fail "$f has the RUNPATH $rp (not relative to \$ORIGIN)";; esac
done
if grep -rlI -e "$BUILD" -e "$SRC" "$P" >"$T/refs"; then fail "installed files name the build or source tree: $(cat "$T/refs")"; fi
[ -f "$P/include/ftstune/controller.h" ] && [ -f "$P/include/ftstune/controller.hpp" ] || fail "public headers"
[ "$(ls "$P/include/ftstune")" = "$(printf 'controller.h\ncontroller.hpp')" ] || fail "only the public headers: $(ls "$P/include/ftstune")"

# the executable, with the installed default problem and data
version=$(clean "$P/bin/ftstune" --version) || fail "ftstune --version"
[ "$version" = "$("$BUILD/ftstune" --version)" ] || fail "version $version"
(cd "$T" && clean "$P/bin/ftstune" simulate --out "$T/sim" "$P/share/ftstune/problems/paper-helix.toml" >/dev/null) ||
  fail "installed ftstune simulate"
(cd "$T" && clean "$P/bin/ftstune" simulate --out "$T/survey" "$P/share/ftstune/problems/waypoints-survey.toml" >/dev/null) ||
  fail "installed ftstune simulate of the survey mission"

# the Python module: from lib/python3/dist-packages, and through the .pth a /usr/local install relies on
if [ "$WITH_PY" = ON ]; then
  script="import ftstune, numpy as np
p = ftstune.load()
assert p.source.endswith('share/ftstune/problems/paper-helix.toml'), p.source
tr = ftstune.simulate(p)
c = ftstune.Controller(p)
for k in range(len(tr)):
    f, tau = c.step(k, tr.b[k], tr.v[k], tr.R[k], tr.Omega[k])
    assert f == tr.f[k] and np.array_equal(tau, tr.tau[k]), k
print('python: ok', ftstune.__file__)"
  (cd "$T" && clean PYTHONPATH="$P/lib/python3/dist-packages" "$PY" -c "$script") | grep -q "^python: ok $P/" ||
    fail "the installed Python module"
  pth=$(ls "$P"/lib/python3.*/dist-packages/ftstune.pth) || fail "no ftstune.pth"
  (cd "$T" && clean "$PY" -c "import site; site.addsitedir('$(dirname "$pth")'); $script") | grep -q "^python: ok" ||
    fail "the module through $pth"
fi

# the embedding examples, built against the prefix with find_package(ftstune)
for ex in c cpp; do
  clean cmake -S "$SRC/examples/embed/$ex" -B "$T/ex-$ex" -DCMAKE_PREFIX_PATH="$P" >"$T/ex-$ex.log" 2>&1 &&
    clean cmake --build "$T/ex-$ex" >>"$T/ex-$ex.log" 2>&1 || { cat "$T/ex-$ex.log"; fail "building examples/embed/$ex"; }
done
out_c=$(cd "$T" && clean "$T/ex-c/fly_c") || fail "fly_c"
echo "$out_c"
out_cpp=$(cd "$T" && clean "$T/ex-cpp/fly_cpp") || fail "fly_cpp"
echo "$out_cpp"
# fly_c's own LGVI plant and simulate's agree on the final error (to rounding: other code)
want=$("$PY" -c "import json; print(json.load(open('$T/sim/summary.json'))['final_position_error'])")
got=$(echo "$out_c" | sed -n 's/.*final position error \([^ ]*\) m.*/\1/p')
"$PY" -c "import sys; g, w = float('$got'), float('$want'); sys.exit(0 if abs(g - w) <= 1e-9 + 1e-6 * abs(w) else 1)" ||
  fail "fly_c's final position error $got differs from simulate's $want"
e_cpp=$(echo "$out_cpp" | sed -n 's/.*final position error \([^ ]*\) m.*/\1/p')
"$PY" -c "import sys; sys.exit(0 if float('$e_cpp') < 0.01 else 1)" || fail "fly_cpp's final error $e_cpp (>= 1 cm)"

# the C example with pkg-config alone
flags=$(clean PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --cflags --libs ftstune) || fail "pkg-config ftstune"
libdir=$(clean PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --variable=libdir ftstune)
clean cc -o "$T/fly_pc" "$SRC/examples/embed/c/fly.c" $flags -lm -Wl,-rpath,"$libdir" || fail "cc with pkg-config"
(cd "$P/share/ftstune" && clean "$T/fly_pc" problems/paper-helix.toml) | grep -q "final position error $got m" ||
  fail "the pkg-config build flies differently"

# the prefix moved: everything is relative to it
mv "$P" "$T/moved"
clean "$T/moved/bin/ftstune" --version >/dev/null || fail "ftstune after moving the prefix"
(cd "$T" && clean "$T/moved/bin/ftstune" reproduce >/dev/null) || fail "the default problem after the move"
# an install without its data never falls back to the builder's source tree
rm -rf "$T/moved/share"
if (cd "$T" && clean "$T/moved/bin/ftstune" reproduce >"$T/nodata.log" 2>&1); then
  fail "an install without share/ftstune still found a default problem"
fi
grep -q "moved/share/ftstune/problems/paper-helix.*cannot open" "$T/nodata.log" ||
  fail "the error does not name the installed path: $(cat "$T/nodata.log")"
if [ "$WITH_PY" = ON ]; then
  (cd "$T" && clean PYTHONPATH="$T/moved/lib/python3/dist-packages" "$PY" -c "import ftstune
try:
    ftstune.load()
except FileNotFoundError as e:
    print('missing:', e)") | grep -q "missing:.*moved/share/ftstune" || fail "the module found a default problem without share/"
fi
echo "install: ok"
