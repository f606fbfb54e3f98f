#!/usr/bin/env bash
# Hostile input, round two (issue 28): each case failed before its fix.
#   hostile_test.sh CASE FTSTUNE SOURCE_DIR
# CASE: outputs (item 1, 8, 11's paths), loader (4, 6, 11's inputs), campaign (5, 9),
# interrupts (7), nonfinite (10), minor (11).
set -u
CASE="$1"
FT="$2"
SRC="$3"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1
fail=0
pass=0
P="$SRC/problems/paper-helix.toml"
TUNE="$SRC/problems/paper-helix-tune.toml"
CP="$SRC/problems/paper-helix-campaign.toml"
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }
# expect NAME RC PATTERN -- command...: exit code RC, PATTERN in stderr+stdout, within 60 s
expect() {
  local name="$1" want="$2" pattern="$3"
  shift 4
  local out rc
  out=$(timeout 60 "$@" 2>&1)
  rc=$?
  if [ "$rc" != "$want" ]; then
    bad "$name: exit $rc, expected $want"; echo "$out" | tail -4; return
  fi
  if [ -n "$pattern" ] && ! grep -qE -- "$pattern" <<<"$out"; then
    bad "$name: output lacks /$pattern/"; echo "$out" | tail -4; return
  fi
  ok
}
# a refusal before the work: the command's header never reached stdout
no_stdout() {  # no_stdout NAME -- command...
  local name="$1"
  shift 2
  local out
  out=$(timeout 60 "$@" 2>/dev/null)
  [ -z "$out" ] && ok || { bad "$name: printed on stdout before refusing"; echo "$out" | head -2; }
}
kind() { stat -c %F "$1" 2>/dev/null; }

case "$CASE" in
outputs)
  # 1. an output that exists and is not a regular file is refused before any work, unchanged
  mknod nulldev c 1 3 2>/dev/null || { echo "SKIP mknod (not root): the FIFO and symlink cases run"; }
  mkfifo fifo
  ln -s /proc/self/fd/1 link
  for target in nulldev fifo link; do
    [ -e "$target" ] || [ -L "$target" ] || continue
    before=$(kind "$target")
    expect "reproduce --json $target" 2 "not a regular file" -- "$FT" reproduce "$P" --json "$target" --quiet
    no_stdout "reproduce --json $target" -- "$FT" reproduce "$P" --json "$target" --quiet
    expect "verify --json $target" 2 "not a regular file" -- "$FT" verify "$P" --json "$target" --tf 1
    expect "gap --json $target" 2 "not a regular file" -- "$FT" gap "$P" --json "$target" --quiet
    expect "tune --out $target" 2 "not a regular file" -- "$FT" tune "$TUNE" --out "$target"
    expect "simulate --out $target" 2 "not a directory" -- "$FT" simulate "$P" --out "$target"
    [ "$(kind "$target")" = "$before" ] && ok || bad "$target was replaced: now $(kind "$target")"
  done
  # a full disk (here: the file-size limit, SIGXFSZ ignored so that write() fails with EFBIG) is
  # an error, never exit 0, and leaves nothing half-written
  out=$( (trap '' XFSZ; ulimit -f 8; "$FT" reproduce "$P" --json big.json --quiet) 2>&1 >/dev/null)
  rc=$?
  [ "$rc" = 1 ] && grep -q "big.json" <<<"$out" && [ ! -e big.json ] && ! ls big.json.tmp-* >/dev/null 2>&1 \
    && ok || { bad "write error: exit $rc, big.json $(ls big.json* 2>/dev/null)"; echo "$out" | tail -2; }
  # 8. the whole output plan is checked first: parents created, no output twice, none inside another
  expect "gap --json newdir/sub/g.json" 0 "" -- "$FT" gap "$P" --set "scenario.study=[[0.01,0.2]]" --json newdir/sub/g.json --quiet
  [ -s newdir/sub/g.json ] && ok || bad "gap did not create newdir/sub/g.json"
  expect "tune --out newdir2/t.toml" 0 "" -- "$FT" tune "$TUNE" --max-evals 20 --out newdir2/t.toml
  [ -s newdir2/t.toml ] && ok || bad "tune did not create newdir2/t.toml"
  expect "reproduce --out rr --json rr/summary.json" 2 "inside the output folder rr" -- "$FT" reproduce "$P" --out rr --json rr/summary.json
  [ -e rr ] && bad "reproduce created rr before refusing" || ok
  expect "tune --json od/x.json --out od (a file as another's folder)" 2 "its folder od is another output file" -- \
    "$FT" tune "$TUNE" --json od/x.json --out od
  [ -e od ] && bad "tune created od before refusing" || ok
  ln -s nowhere dangling
  expect "simulate --out a dangling symbolic link" 2 "a symbolic link to nothing" -- "$FT" simulate "$P" --tf 0.1 --out dangling
  expect "report --out a dangling symbolic link" 2 "a symbolic link to nothing" -- "$FT" report "$P" --tf 0.1 --out dangling
  [ "$(readlink dangling)" = nowhere ] && [ ! -e nowhere ] && ok || bad "the dangling link was followed"
  expect "tune --out same.toml --json same.toml" 2 "named twice" -- "$FT" tune "$TUNE" --out same.toml --json same.toml
  expect "tune --out ./a/../same.toml --json same.toml" 2 "named twice" -- "$FT" tune "$TUNE" --out ./a/../same.toml --json same.toml
  [ -e same.toml ] && bad "same.toml written" || ok
  # 11. empty paths and control characters
  expect "--out ''" 2 "--out: an empty path" -- "$FT" simulate "$P" --out ""
  expect "report --out ''" 2 "an empty path" -- "$FT" report "$P" --out ""
  expect "simulate ''" 2 "PROBLEM: an empty path" -- "$FT" simulate "" --out x
  out=$("$FT" simulate "$P" --out $'new\nline' 2>&1)
  [ "$(printf '%s\n' "$out" | wc -l)" = 1 ] && grep -q "control character" <<<"$out" && ok || bad "a newline in a path: $out"
  ;;
loader)
  # 4. nesting depth and key-path length bounded before toml++ parses (it recursed)
  python3 -c "print('[' + '.'.join(['a'] * 50000) + ']')" > deep-header.toml
  python3 -c "print('[meta.' + '.'.join(['a'] * 40000) + ']')" > deep-meta.toml
  python3 -c "print('[meta]\nx = ' + '[' * 40000 + ']' * 40000)" > deep-array.toml
  python3 -c "print('[meta]\nx = ' + '{a=' * 30000 + '1' + '}' * 30000)" > deep-inline.toml
  for f in deep-header deep-meta deep-array deep-inline; do
    for cmd in simulate tune campaign; do
      expect "$cmd $f.toml" 2 "$f.toml: line [0-9]+: (a key of more than 16 dotted parts|arrays or inline tables nested more than 16|more than 10000 .\..)" \
        -- "$FT" $cmd "$f.toml" --out "out-$cmd"
    done
    expect "verify $f.toml" 2 "$f.toml: line [0-9]+: " -- "$FT" verify "$f.toml" --json out-verify.json
  done
  deep=$(python3 -c "print('[' * 50000 + ']' * 50000)")
  expect "--set a 50 000-deep value" 2 "plant.m: the value has arrays or inline tables nested" -- "$FT" simulate "$P" --out o --set "plant.m=$deep"
  long=$(python3 -c "print('.'.join(['a'] * 50000))")
  expect "--set a 50 000-part key" 2 "a key of more than 16 dotted parts" -- "$FT" simulate "$P" --out o --set "$long=1"
  # a multi-line string closed by four or five quotes ("""a"""" is a") must not hide what follows
  # from the check (found by the review: a 50 000-part key after it crashed the loader)
  for tail in "[$(python3 -c "print('.'.join(['b'] * 50000))")]" "$(python3 -c "print('.'.join(['a'] * 50000))") = 1" \
              "[$(python3 -c "print('.'.join(['b'] * 20))")]" "q = {$(python3 -c "print('a.' * 20)")b = 1}"; do
    printf '[meta]\nzz = """a""""\n%s\n' "$tail" > quotes.toml
    expect "a key after a four-quote string" 2 "quotes.toml: line 3: (a key of more than 16 dotted parts|more than 10000 '.')" \
      -- "$FT" simulate quotes.toml --out o
  done
  printf '[meta]\nzz = """a"""""\nyy = \x27\x27\x27b\x27\x27\x27\x27\x27\n' > fine5.toml
  cat "$P" >> fine5.toml
  expect "strings closed by five quotes still load" 0 "" -- "$FT" simulate fine5.toml --tf 0.05 --out fine5
  # ...while the structures a problem file has still load: 3-level arrays, dotted keys, strings with brackets
  cat > fine.toml <<'EOF'
[meta]
note = "[[[ not [ an { array"  # a comment with [[[ and a.b.c.d
'quoted.key' = 'a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r'
nested = [[[1, 2], [3]], [[4]]]
table = { a = 1, b = { c = [1, 2] } }
EOF
  cat "$P" >> fine.toml
  expect "a file with brackets in strings and 3-level arrays loads" 0 "" -- "$FT" simulate fine.toml --tf 0.05 --out fine
  # 6. inputs that are not regular files are refused at once (opened without blocking)
  mkfifo fifo.toml fifo.json
  expect "simulate FIFO" 2 "not a regular file" -- "$FT" simulate fifo.toml --out o
  expect "certify --check FIFO" 2 "FIFO" -- "$FT" certify --check fifo.json
  # 11. a read error is an error, not an empty file
  expect "simulate /proc/self/mem" 2 "cannot read the problem file" -- "$FT" simulate /proc/self/mem --out o
  [ -e o ] && bad "a refused problem wrote o" || ok
  ;;
campaign)
  # 5. --resume on a non-empty folder that is not a campaign: refused, nothing deleted
  mkdir -p notcamp/worst
  echo keep > notcamp/worst/precious.txt
  expect "campaign --resume on a non-campaign folder" 2 "holds no campaign" -- "$FT" campaign "$CP" --resume --out notcamp --samples 100
  no_stdout "campaign --resume on a non-campaign folder" -- "$FT" campaign "$CP" --resume --out notcamp --samples 100
  [ "$(cat notcamp/worst/precious.txt 2>/dev/null)" = keep ] && [ "$(ls notcamp | wc -l)" = 1 ] && ok || bad "notcamp changed: $(ls -R notcamp)"
  # a user's file inside a real campaign's worst/ survives a resume
  expect "campaign" 0 "" -- "$FT" campaign "$CP" --out c1 --samples 300
  echo keep > c1/worst/precious.txt
  echo keep > c1/figures/data/mine.csv
  expect "campaign --resume" 0 "" -- "$FT" campaign "$CP" --resume --out c1 --samples 300
  [ -s c1/worst/precious.txt ] && [ -s c1/figures/data/mine.csv ] && [ -s c1/worst/index.csv ] && ok || bad "a resume deleted the user's files"
  # ...even one named as the tool names its files, when the last index.csv does not list it
  echo mine > c1/worst/rank-11-sample-5.toml
  echo mine > c1/figures/data/failures_mine.csv
  expect "campaign --resume again" 0 "" -- "$FT" campaign "$CP" --resume --out c1 --samples 300
  [ -s c1/worst/rank-11-sample-5.toml ] && [ -s c1/figures/data/failures_mine.csv ] && ok || bad "a resume deleted files named like its own"
  # 6. merge with a FIFO as a shard's manifest or block: refused at once
  expect "shard 0/2" 0 "" -- "$FT" campaign "$CP" --out s0 --samples 2000 --shard 0/2
  expect "shard 1/2" 0 "" -- "$FT" campaign "$CP" --out s1 --samples 2000 --shard 1/2
  cp -r s1 s1f && rm s1f/manifest.txt && mkfifo s1f/manifest.txt
  expect "merge, a FIFO manifest" 2 "FIFO" -- "$FT" merge s0 s1f --out m1
  no_stdout "merge, a FIFO manifest" -- "$FT" merge s0 s1f --out m1
  cp -r s1 s1b && b=$(ls s1b/blocks | head -1) && [ -n "$b" ] && rm "s1b/blocks/$b" && mkfifo "s1b/blocks/$b" || bad "shard 1/2 has no block"
  expect "merge, a FIFO block" 2 "FIFO" -- "$FT" merge s0 s1b --out m2
  cp -r s1 s1m && ln -sf /proc/self/mem s1m/manifest.txt
  expect "merge, a manifest that is /proc/self/mem" 2 "manifest.txt: cannot read" -- "$FT" merge s0 s1m --out m3
  no_stdout "merge, a manifest that is /proc/self/mem" -- "$FT" merge s0 s1m --out m3
  # 9. figures are drawn before the manifest says complete, under the lock
  mkdir -p fakebin
  printf '#!/bin/sh\nexit 1\n' > fakebin/gnuplot
  chmod +x fakebin/gnuplot
  expect "campaign, gnuplot fails on every figure: exit 1" 1 "gnuplot failed on" -- env PATH="$T/fakebin:$PATH" "$FT" campaign "$CP" --out c2 --samples 300
  printf '#!/bin/sh\nsleep 30\n' > fakebin/gnuplot
  env PATH="$T/fakebin:$PATH" "$FT" campaign "$CP" --out c3 --samples 300 >c3.log 2>&1 &
  pid=$!
  for _ in $(seq 1 100); do [ -e c3/figures/cdf_final_position_error.gp ] && break; sleep 0.1; done
  sleep 0.5
  grep -q "state complete" c3/manifest.txt 2>/dev/null && bad "manifest complete while the figures are drawn" || ok
  expect "a second --resume while the first draws waits for the lock" 2 "being written by another process" -- "$FT" campaign "$CP" --resume --out c3 --samples 300 --lock-wait 0.5
  kill -INT $pid
  wait $pid
  rc=$?
  [ "$rc" = 130 ] && ok || bad "SIGINT while drawing: exit $rc, expected 130"
  grep -q "state complete" c3/manifest.txt && bad "SIGINT while drawing left the manifest complete" || ok
  expect "resume after SIGINT while drawing" 0 "" -- "$FT" campaign "$CP" --resume --out c3 --samples 300
  grep -q "state complete" c3/manifest.txt && [ -s c3/figures/cdf_final_position_error.png ] && ok || bad "resume did not complete c3"
  ;;
interrupts)
  # 7. SIGINT/SIGTERM honoured in every long loop: exit 128 + signal within 3 s, nothing written
  # unless the format marks it incomplete
  stop() {  # stop NAME SIGNAL OUTPUT -- command...: the command is signalled after 1.5 s
    local name="$1" sig="$2" output="$3"
    shift 4
    "$@" >"$name.log" 2>&1 &
    local pid=$! t0 rc
    sleep 1.5
    kill -"$sig" $pid
    t0=$(date +%s%N)
    wait $pid
    rc=$?
    local ms=$((($(date +%s%N) - t0) / 1000000))
    local want=$((128 + $(kill -l "$sig"))) limit=$((3000 * ${FTSTUNE_TEST_SLOWDOWN:-1}))
    [ "$rc" = "$want" ] && [ "$ms" -lt "$limit" ] && ok || { bad "$name: exit $rc after $ms ms (want $want within $limit ms)"; tail -2 "$name.log"; }
    if [ -n "$output" ] && [ -e "$output" ]; then bad "$name: wrote $output although interrupted"; fi
  }
  stop simulate-cvode INT cv -- "$FT" simulate "$P" --plant cvode --tf 3000 --out cv
  stop simulate-cvode-term TERM cv -- "$FT" simulate "$P" --plant cvode --tf 3000 --out cv
  stop gap TERM gap.json -- "$FT" gap "$P" --set "scenario.study=[[0.01,3000]]" --json gap.json --quiet
  stop falsify INT worst.toml -- "$FT" falsify "$P" --budget 1000000 --tf 2000 --out worst.toml
  stop verify INT verify.json -- "$FT" verify "$P" --set "scenario.study=[[0.01,3000],[0.01,3000],[0.01,3000]]" --json verify.json
  # tune keeps the best point so far, in files marked incomplete that still load
  stop tune INT "" -- "$FT" tune "$TUNE" --multistart 500 --max-evals 100000 --time-limit 600 --out tuned.toml --json tuned.json
  head -1 tuned.toml | grep -q "^# INCOMPLETE: the search was interrupted (signal 2)" && grep -q "^complete = false" tuned.toml \
    && grep -q '"complete": false' tuned.json && ok || bad "tune on SIGINT: tuned.toml/tuned.json not marked incomplete"
  expect "the incomplete tuned file loads" 0 "" -- "$FT" simulate tuned.toml --tf 0.5 --out tuned-sim
  ;;
nonfinite)
  # 10. a verdict read from a non-finite V or noise floor is "undetermined", exit 1 with the reason
  K="discrete.K=[1e308,1e307,1]"
  expect "simulate, K = 1e308" 1 "undetermined: V or its noise floor is not finite at [0-9]+ steps" -- "$FT" simulate "$P" --set "$K" --out k
  grep -q '"rounding_level_of_run": "undetermined"' k/summary.json && ok || bad "summary.json lacks an undetermined verdict"
  grep -q '"rounding_level_of_run": true' k/summary.json && bad "summary.json reads a non-finite floor as rounding" || ok
  expect "verify, K = 1e308" 1 "undetermined" -- "$FT" verify "$P" --set "$K" --set "scenario.study=[[0.01,1]]" --json v.json
  grep -q '"undetermined": true' v.json && ok || bad "verify JSON lacks undetermined claims"
  expect "reproduce, K = 1e308" 1 "UNDETERMINED" -- "$FT" reproduce "$P" --set "$K" --set "scenario.study=[[0.01,5]]" --quiet
  out=$("$FT" reproduce "$P" --set "$K" --set "scenario.study=[[0.01,5]]" --quiet 2>/dev/null)
  grep -q "AGREES\|DISAGREES" <<<"$(grep 'discrete, ' <<<"$out")" && bad "reproduce compared an undetermined run with Table 1" || ok
  expect "gap, K = 1e308" 1 "undetermined" -- "$FT" gap "$P" --tf 1 --set "$K" --json g.json --quiet
  expect "certify, r_x = [-1e308, 1e308]" 2 "certify.region.r_x: must have a finite width" -- \
    "$FT" certify "$SRC/problems/hover-attitude-certify.toml" --set "certify.region.r_x=[-1e308,1e308]"
  expect "campaign, position half-width 1e308" 2 "campaign.position.half_width: must be <= 1e6" -- \
    "$FT" campaign "$CP" --out cx --samples 100 --set "campaign.position.half_width=[1e308,1e308,1e308]"
  expect "campaign, radius 1e308" 2 "campaign.angular_velocity.radius" -- \
    "$FT" campaign "$CP" --out cx --samples 100 --set "campaign.angular_velocity.radius=1e308"
  [ -e cx ] && bad "a refused campaign created cx" || ok
  ;;
minor)
  # 11. the rest: each refused with exit 2 and a short message, before any work
  expect "report.tune_optimizer=nlopt:BOGUS" 2 "report.tune_optimizer: the optimizer nlopt:BOGUS: unknown NLopt algorithm" -- \
    "$FT" report "$P" --set report.tune_optimizer=nlopt:BOGUS --out rep
  no_stdout "report.tune_optimizer=nlopt:BOGUS" -- "$FT" report "$P" --set report.tune_optimizer=nlopt:BOGUS --out rep
  expect "tune --local BOGUS" 2 "the local optimizer \(--local\): unknown NLopt algorithm" -- "$FT" tune "$TUNE" --local BOGUS --out t.toml
  expect "tune --optimizer nlopt:BOGUS" 2 "unknown NLopt algorithm" -- "$FT" tune "$TUNE" --optimizer nlopt:BOGUS --out t.toml
  expect "certify --check FOLDER" 2 "a folder, not a file" -- "$FT" certify --check "$T"
  out=$("$FT" certify --check "$T" 2>&1)
  grep -q "basic_ios\|iostream" <<<"$out" && bad "certify --check FOLDER printed a raw libstdc++ message" || ok
  expect "certify.alpha with condition decrease" 2 'certify.alpha: applies only with condition = "rate"' -- \
    "$FT" certify "$SRC/problems/hover-attitude-certify.toml" --set certify.alpha=0.5
  long=$(python3 -c "print('x' * 100000)")
  out=$(FTSTUNE_SIMD_ISA="$long" "$FT" campaign "$CP" --out cz --samples 100 2>&1)
  rc=$?
  [ "$rc" = 2 ] && [ "${#out}" -lt 400 ] && ok || bad "a 100 kB FTSTUNE_SIMD_ISA: exit $rc, ${#out} bytes of message"
  expect "campaign --samples 1e12 (the documented maximum)" 2 "the summary needs about [0-9.]+ GiB" -- \
    "$FT" campaign "$CP" --out cbig --samples 1000000000000
  [ -e cbig ] && bad "the refused 1e12 campaign created cbig" || ok
  ;;
*)
  echo "unknown case $CASE"
  exit 2
  ;;
esac
echo "hostile $CASE: $pass passed, $fail failed"
[ "$fail" = 0 ]
