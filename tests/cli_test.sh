#!/usr/bin/env bash
# Command-line behaviour: exit codes (0 ok, 1 numerical failure, 2 bad input), one-line
# errors naming the key, the files simulate writes, and nothing written on bad input.
set -u
FT="$1"
SRC="$2"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
check() {  # check NAME EXPECTED_RC PATTERN -- command...
  local name="$1" want="$2" pattern="$3"
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" != "$want" ]; then
    echo "FAIL $name: exit $rc, expected $want"; echo "$out" | head -5; fail=$((fail + 1)); return
  fi
  if [ -n "$pattern" ] && ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL $name: output lacks /$pattern/"; echo "$out" | head -5; fail=$((fail + 1)); return
  fi
  pass=$((pass + 1))
}
P="$SRC/problems/paper-helix.toml"

check help 0 "simulate" -- "$FT" --help
check simulate-help 0 "--scheme" -- "$FT" simulate --help
check no-subcommand 2 "error" -- "$FT"
check unknown-option 2 "error" -- "$FT" simulate "$P" --out "$T/x" --frobnicate
check bad-scheme 2 "scheme" -- "$FT" simulate "$P" --scheme hybrid --out "$T/x"
check missing-file 2 "cannot open" -- "$FT" simulate "$T/none.toml" --out "$T/x"
check bad-p 2 "discrete.p: must satisfy 1 < p < 2" -- "$FT" simulate "$P" --set discrete.p=2.5 --out "$T/bad"
[ -e "$T/bad" ] && { echo "FAIL bad-p wrote $T/bad"; fail=$((fail + 1)); }
check bad-J 2 "plant.J: must be positive definite" -- "$FT" simulate "$P" --set "plant.J=[0.1,-0.1,0.1]" --out "$T/bad"
check bad-dt 2 "scenario.dt: must be > 0" -- "$FT" simulate "$P" --dt 0 --out "$T/bad"
printf '[plant]\nm = = 4\n' > "$T/malformed.toml"
check malformed 2 "malformed.toml:2.*malformed TOML" -- "$FT" simulate "$T/malformed.toml" --out "$T/bad"
check simulate-ok 0 "wrote" -- "$FT" simulate "$P" --set discrete.kl=1.0 --tf 1 --out "$T/sim"
head -1 "$T/sim/trajectory.csv" | grep -q '^k,t,b_x,b_y,b_z,v_x,v_y,v_z,bd_x,bd_y,bd_z,R_11,R_12,R_13,R_21,R_22,R_23,R_31,R_32,R_33,Omega_x,Omega_y,Omega_z,f,tau_x,tau_y,tau_z,V_pos,V_att,V_l,att_err' \
  && pass=$((pass + 1)) || { echo "FAIL csv header"; fail=$((fail + 1)); }
rows=$(($(wc -l < "$T/sim/trajectory.csv") - 1))
[ "$rows" = 101 ] && pass=$((pass + 1)) || { echo "FAIL csv rows: $rows, expected 101"; fail=$((fail + 1)); }
grep -q '"status": "ok"' "$T/sim/summary.json" && grep -q '"kl": 1.0' "$T/sim/summary.json" && grep -q '"versions"' "$T/sim/summary.json" \
  && pass=$((pass + 1)) || { echo "FAIL summary.json content"; fail=$((fail + 1)); }
# numerical failure: b_err = 0 with v_err != 0 at step 0 is the singularity of (37)
check singular 1 "singular at step 0" -- "$FT" simulate "$P" --set "scenario.b0=[0.0,0.6,0.0]" --set "scenario.v0=[1.0,0.0,0.0]" --out "$T/sing"
grep -q '"status": "singular"' "$T/sing/summary.json" && pass=$((pass + 1)) || { echo "FAIL singular summary"; fail=$((fail + 1)); }
check continuous 0 "scheme continuous" -- "$FT" simulate "$P" --scheme continuous --tf 0.5 --out "$T/cont"
check reproduce 0 "Not the paper's study" -- "$FT" reproduce "$P" --set scenario.study="[[0.01,0.2],[0.05,1.0]]" --json "$T/rep.json" --quiet
check reproduce-paper 0 "Against the paper's Table 1" -- "$FT" reproduce "$P" --quiet
check reproduce-own 0 "Not the paper's study" -- "$FT" reproduce "$SRC/problems/quad-1kg-lemniscate.toml" --quiet
"$FT" reproduce "$SRC/problems/quad-1kg-lemniscate.toml" --quiet 2>&1 | grep -q "Table 1 says\|runs agree" \
  && { echo "FAIL reproduce-own speaks of Table 1 on a user's problem"; fail=$((fail + 1)); }
grep -q '"runs"' "$T/rep.json" && grep -q '"dV_max_att"' "$T/rep.json" && pass=$((pass + 1)) || { echo "FAIL reproduce json"; fail=$((fail + 1)); }
check bench 0 "rollout_us=[0-9.]+ step_ns=[0-9.]+ allocations_per_step=0$" -- "$FT" bench "$P" --repeats 5
# the CVODE plant: a solver failure is exit 1 with CVODE's message; gap prints its table
check cvode-ok 0 "CVODE \(sampled" -- "$FT" simulate "$P" --plant cvode --tf 0.5 --out "$T/cv"
grep -q '"rhs_evals"' "$T/cv/summary.json" && pass=$((pass + 1)) || { echo "FAIL cvode summary"; fail=$((fail + 1)); }
check cvode-fail 1 "CV_TOO_MUCH_WORK" -- "$FT" simulate "$P" --plant cvode --set cvode.max_steps=2 --tf 0.5 --out "$T/cvf"
check cvode-rtol 2 "cvode.rtol: must be > 0" -- "$FT" simulate "$P" --plant cvode --set cvode.rtol=0 --out "$T/cvr"
check mode-needs-cvode 2 "needs --plant cvode" -- "$FT" simulate "$P" --mode continuous --out "$T/m"
check gap 0 "max\|db\|" -- "$FT" gap "$P" --set scenario.study="[[0.01,0.5],[0.05,2.5]]" --json "$T/gap.json" --quiet
grep -q '"max_position_difference"' "$T/gap.json" && pass=$((pass + 1)) || { echo "FAIL gap json"; fail=$((fail + 1)); }
check bench-cvode 0 "cvode_run_ms=[0-9.]+ steps=[0-9]+ rhs_evals=[0-9]+" -- "$FT" bench "$P" --plant cvode --repeats 2
# tune: the tuned file is a complete problem that simulate runs on; bad optimiser names exit 2
TP="$SRC/problems/paper-helix-tune.toml"
check tune 0 "discrete.kl" -- "$FT" tune "$TP" --optimizer nlopt:LN_SBPLX --max-evals 60 --out "$T/tuned.toml" --json "$T/hist.json" --quiet
grep -q '^optimizer = "nlopt:LN_SBPLX"' "$T/tuned.toml" && grep -q '^seed = 1' "$T/tuned.toml" && grep -q '^final_cost' "$T/tuned.toml" \
  && pass=$((pass + 1)) || { echo "FAIL tuned file record"; fail=$((fail + 1)); }
grep -q '"history"' "$T/hist.json" && pass=$((pass + 1)) || { echo "FAIL tune history json"; fail=$((fail + 1)); }
check tuned-simulates 0 "wrote" -- "$FT" simulate "$T/tuned.toml" --out "$T/tuned-sim"
check tune-bad-optimizer 2 "unknown NLopt algorithm" -- "$FT" tune "$TP" --optimizer nlopt:LN_NOPE --quiet
check tune-gradient-optimizer 2 "needs gradients" -- "$FT" tune "$TP" --optimizer nlopt:LD_LBFGS --quiet
check tune-no-section 2 "no \[tune\] section" -- "$FT" tune "$P" --quiet
check bench-cost 0 "cost_evals_per_s_1t=[0-9.]+ cost_evals_per_s_2t=[0-9.]+ jet_over_double=[0-9.]+" -- "$FT" bench "$TP" --cost --repeats 40
# verify, tolerance, falsify
check verify 0 "decrease held to rounding|violated at step" -- "$FT" verify "$P" --set scenario.study="[[0.01,0.5]]" --json "$T/verify.json" --quiet
grep -q '"significant_positive_increments"' "$T/verify.json" && grep -q '"dV_argmax_step"' "$T/verify.json" && grep -q '"plant": "cvode"' "$T/verify.json" \
  && pass=$((pass + 1)) || { echo "FAIL verify json"; fail=$((fail + 1)); }
check tolerance-psi 2 "psi_max" -- "$FT" tolerance "$P" --s-max 0.1 --psi-max 1.0
check tolerance-s 2 "s-max" -- "$FT" tolerance "$P" --s-max 0 --psi-max 0.5
check tolerance 0 "bound \(82\)" -- "$FT" tolerance "$P" --set discrete.kl=0.5 --tf 2 --s-max 0.1 --psi-max 0.5 --random-runs 2 --json "$T/tol.json"
grep -q '"bound_impulse"' "$T/tol.json" && grep -q '"empirical_torque"' "$T/tol.json" && grep -q '"ratio"' "$T/tol.json" \
  && pass=$((pass + 1)) || { echo "FAIL tolerance json"; fail=$((fail + 1)); }
check falsify 0 "worst case found by the search" -- "$FT" falsify "$P" --set discrete.kl=0.5 --tf 1 --objective final_error --budget 40 --out "$T/worst.toml"
check falsify-replay 0 "" -- "$FT" simulate "$T/worst.toml" --out "$T/worst"
check falsify-bad-optimizer 2 "unknown NLopt algorithm" -- "$FT" falsify "$P" --optimizer nlopt:GN_NOPE --budget 5
# report: every listed file, valid PNGs of non-trivial size, SVGs that parse, CSV = trajectory
check report 0 "wrote the report" -- "$FT" report "$P" --set scenario.study="[[0.01,1.0],[0.05,5.0]]" --out "$T/rep" --quiet
for f in report.md tuned-problem.toml data/discrete_dt0.01.csv figures/trajectory3d.gp figures/errors_discrete_dt0.01.gp \
         figures/lyapunov_continuous_dt0.05.gp figures/cvode_gap.gp figures/errors_tuned_discrete.gp; do
  [ -s "$T/rep/$f" ] && pass=$((pass + 1)) || { echo "FAIL report file $f"; fail=$((fail + 1)); }
done
for gp in "$T"/rep/figures/*.gp; do
  b="${gp%.gp}"
  if head -c 8 "$b.png" 2>/dev/null | od -An -tx1 | tr -d ' \n' | grep -q '^89504e470d0a1a0a' && [ "$(stat -c %s "$b.png")" -gt 5000 ]; then
    pass=$((pass + 1)); else echo "FAIL $b.png is not a valid PNG of non-trivial size"; fail=$((fail + 1)); fi
  python3 -c "import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); sys.exit(0 if r.tag.endswith('svg') else 1)" "$b.svg" \
    && pass=$((pass + 1)) || { echo "FAIL $b.svg does not parse"; fail=$((fail + 1)); }
done
"$FT" simulate "$P" --tf 1.0 --out "$T/rep-sim" >/dev/null 2>&1
python3 - "$T/rep/data/discrete_dt0.01.csv" "$T/rep-sim/trajectory.csv" <<'PY' && pass=$((pass + 1)) || { echo "FAIL figure CSV does not match the trajectory"; fail=$((fail + 1)); }
import csv, math, sys
fig = list(csv.DictReader(open(sys.argv[1])))
tr = list(csv.DictReader(open(sys.argv[2])))
assert len(fig) == len(tr), (len(fig), len(tr))
for a, b in zip(fig, tr):
    e = math.dist([float(b["b_" + c]) for c in "xyz"], [float(b["bd_" + c]) for c in "xyz"])
    assert abs(float(a["pos_err"]) - e) <= 1e-12 * max(1.0, e), (a["pos_err"], e)
    assert float(a["att_err"]) == float(b["att_err"]) and float(a["f"]) == float(b["f"])
PY
# the report cases below test files and gnuplot, not numbers: a small tuning budget and one
# random disturbance (the same code; under CI's sanitizers ~20 s less each)
SMALL_REPORT=(--set report.tune_max_evals=20 --set report.tolerance_random_runs=1)
check report-no-gnuplot 0 "install the Debian package gnuplot-nox" -- env PATH=/nonexistent "$FT" report "$P" --set scenario.study="[[0.01,0.5]]" "${SMALL_REPORT[@]}" --out "$T/rep2" --quiet
[ -s "$T/rep2/report.md" ] && [ -s "$T/rep2/figures/trajectory3d.gp" ] && [ ! -e "$T/rep2/figures/trajectory3d.png" ] \
  && grep -q "gnuplot is not installed" "$T/rep2/report.md" && pass=$((pass + 1)) || { echo "FAIL report without gnuplot"; fail=$((fail + 1)); }
# ---- hostile input and faults: one case per defect found -----------------------------------
# 1. falsify: non-finite box values are refused; a zero half-width searches (no overflow, no crash)
check falsify-nan-centre 2 "rotation-center: must be a finite number" -- "$FT" falsify "$P" --budget 4 --tf 0.2 --rotation-center nan 0 0 --out "$T/x.toml"
[ -e "$T/x.toml" ] && { echo "FAIL falsify-nan-centre wrote x.toml"; fail=$((fail + 1)); }
check falsify-zero-width 0 "worst case found" -- "$FT" falsify "$P" --budget 6 --tf 0.2 --omega-max 0 --velocity-max 0
# 2. no shell: a quote in the output directory neither runs a command nor breaks the figures
# a report on a user's problem speaks of it (tracking, its kind), not of Table 1; requirements are reported
check report-own 0 "wrote the report" -- "$FT" report "$SRC/problems/waypoints-survey.toml" --tf 8 --set "scenario.study=[[0.01,8]]" "${SMALL_REPORT[@]}" --out "$T/rep-own" --quiet
grep -q "^## Tracking: waypoints" "$T/rep-own/report.md" && ! grep -q "Table 1\|paper's Fig" "$T/rep-own/report.md" \
  && grep -q "altitude -z" "$T/rep-own/figures/trajectory3d.gp" && pass=$((pass + 1)) \
  || { echo "FAIL report-own: not framed by the user's problem"; fail=$((fail + 1)); }
check report-req 0 "wrote the report" -- "$FT" report "$SRC/problems/paper-helix-requirements.toml" --set "scenario.study=[[0.01,5]]" --set report.tolerance_random_runs=1 --out "$T/rep-req" --quiet
grep -q "requirements at the tuned gains" "$T/rep-req/report.md" && pass=$((pass + 1)) \
  || { echo "FAIL report-req: no requirements in the report"; fail=$((fail + 1)); }
check report-quote 0 "wrote the report" -- "$FT" report "$P" --set "scenario.study=[[0.01,0.2]]" "${SMALL_REPORT[@]}" --out "$T/x'; touch $T/INJECTED; echo '" --quiet
[ -e "$T/INJECTED" ] && { echo "FAIL shell injection ran"; fail=$((fail + 1)); }
ls "$T/x'; touch $T/INJECTED; echo '/figures/"*.png >/dev/null 2>&1 && pass=$((pass + 1)) || { echo "FAIL no figures in a quoted directory"; fail=$((fail + 1)); }
# a figure gnuplot fails on is an error: a fake gnuplot that fails
mkdir -p "$T/fakebin" && printf '#!/bin/sh\nexit 3\n' > "$T/fakebin/gnuplot" && chmod +x "$T/fakebin/gnuplot"
check report-gnuplot-fails 1 "gnuplot failed on" -- env PATH="$T/fakebin:/usr/bin:/bin" "$FT" report "$P" --set "scenario.study=[[0.01,0.2]]" "${SMALL_REPORT[@]}" --out "$T/repfail" --quiet
# 3. threads: capped, said in the message
check threads-cap 2 "threads: must be an integer in \[0, [0-9]+\]" -- "$FT" tolerance "$P" --s-max 0.1 --psi-max 0.5 --threads 100000
# 4. unbounded work: step counts and file sizes refused before allocation, naming the key
check steps-limit 2 "scenario.tf: tf/dt = 1e\+15 steps exceeds scenario.max_steps" -- "$FT" simulate "$P" --dt 1e-9 --tf 1e6 --out "$T/s1"
check steps-overflow 2 "exceeds scenario.max_steps" -- "$FT" simulate "$P" --dt 1e-300 --tf 1 --out "$T/s2"
check dev-zero 2 "not a regular file" -- "$FT" simulate /dev/zero --out "$T/s3"
head -c 1100000 /dev/zero | tr '\0' '#' > "$T/big.toml"
check big-file 2 "larger than 1024 KiB" -- "$FT" simulate "$T/big.toml" --out "$T/s4"
# 5. output paths checked before the work; outputs all-or-nothing
check out-unwritable 2 "/proc/x.toml: cannot write" -- "$FT" tune "$TP" --out /proc/x.toml --max-evals 5 --quiet
check json-unwritable 2 "/proc/x.json: cannot write" -- "$FT" tune "$TP" --out "$T/t5.toml" --json /proc/x.json --max-evals 5 --quiet
[ -e "$T/t5.toml" ] && { echo "FAIL tune wrote t5.toml although --json was unwritable"; fail=$((fail + 1)); }
# 6. seeds the loader can read back; a directory or /dev/null is not a problem file
check seed-too-big 2 "seed: must be an integer" -- "$FT" tune "$TP" --seed 9223372036854775808 --max-evals 5 --quiet
check seed-negative 2 "seed: must be an integer" -- "$FT" tune "$TP" --seed -1 --max-evals 5 --quiet
check dev-null 2 "not a regular file" -- "$FT" simulate /dev/null --out "$T/s6"
check directory-problem 2 "not a regular file" -- "$FT" simulate "$T" --out "$T/s7"
# 7. non-finite numbers: refused naming the key or option
check inf-bound 2 "tune.parameters\[0\].upper: must be finite" -- "$FT" tune "$TP" --set 'tune.parameters=[{name="discrete.kl", lower=0.005, upper=inf}]' --quiet
check nan-thrust 2 "tune.cost.thrust_max: must be finite" -- "$FT" tune "$TP" --set tune.cost.thrust_max=nan --quiet
check inf-rotation 2 "rotation-max: must be a finite number" -- "$FT" falsify "$P" --rotation-max inf --budget 4
check torque-negative 2 "torque-max: must be a finite number >= 0" -- "$FT" falsify "$P" --torque-max -1 --budget 4
check smax-inf 2 "s-max: must be a finite number" -- "$FT" tolerance "$P" --s-max inf --psi-max 0.5
check time-limit-nan 2 "time-limit: must be a finite number" -- "$FT" tune "$TP" --time-limit nan --quiet
# 8. a non-finite value computed anywhere is a failed status naming it, not inf in an ok output
check overflow-reference 1 "non_finite at step 0: the reference" -- "$FT" simulate "$P" --set trajectory.omega=1e160 --out "$T/n1"
check overflow-Vct 1 "non_finite at step 0: V_ct" -- "$FT" simulate "$P" --scheme continuous --set continuous.kt=5e-324 --out "$T/n2"
# a campaign directory whose manifest is a folder (or FIFO, device) is bad input (exit 2: the
# reader never waits on it), one without a manifest is not a campaign (exit 2)
mkdir -p "$T/unreadable/manifest.txt"
check campaign-unreadable-manifest 2 "manifest.txt: cannot read \(a folder, not a file\)" -- "$FT" campaign "$SRC/problems/paper-helix-campaign.toml" --samples 10 --out "$T/unreadable" --resume --no-progress
mkdir -p "$T/nocampaign"
check merge-not-a-campaign 2 "manifest.txt does not exist: not a campaign directory" -- "$FT" merge "$T/nocampaign" --out "$T/merged"
grep -q '"status": "non_finite"' "$T/n2/summary.json" && ! grep -qi 'inf\|nan' "$T/n2/trajectory.csv" && pass=$((pass + 1)) || { echo "FAIL non-finite outputs"; fail=$((fail + 1)); }
# 9. a failure at step 0 reports the initial errors and the real cause
check b0-huge 1 "diverged at step 0: initial state" -- "$FT" simulate "$P" --set "scenario.b0=[1e300,0,0]" --out "$T/m2"
check singular-initial-error 1 "singular at step 0" -- "$FT" simulate "$P" --set "scenario.b0=[0.0,0.6,0.0]" --set "scenario.v0=[1.0,0.0,0.0]" --out "$T/m3"
python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if abs(s['final_position_error'] - 0.0) < 1e-12 else 1)" "$T/m3/summary.json" \
  && pass=$((pass + 1)) || { echo "FAIL initial error of a step-0 failure"; fail=$((fail + 1)); }
check tiny-mass 0 "" -- "$FT" simulate "$P" --set plant.m=1e-300 --tf 0.2 --out "$T/m1"
# 10. interrupts: SIGINT stops with 130, says what is complete, leaves no manifest and no staged file
( setsid "$FT" reproduce "$P" --out "$T/int" --json "$T/int.json" --quiet > "$T/int.out" 2> "$T/int.err"; echo $? > "$T/int.rc" ) &
sleep 1.5; pkill -INT -f "reproduce $P --out $T/int" ; wait
[ "$(cat "$T/int.rc")" = 130 ] && grep -q "interrupted" "$T/int.err" && [ ! -e "$T/int/MANIFEST.json" ] && [ ! -e "$T/int.json" ] \
  && pass=$((pass + 1)) || { echo "FAIL interrupt: rc $(cat "$T/int.rc"), $(cat "$T/int.err" | tail -1)"; fail=$((fail + 1)); }
ls "$T"/int.json.tmp-* >/dev/null 2>&1 && { echo "FAIL interrupt left a staged temporary"; fail=$((fail + 1)); }
[ -s "$T/rep/MANIFEST.json" ] && grep -q '"complete": true' "$T/rep/MANIFEST.json" && pass=$((pass + 1)) || { echo "FAIL manifest of a complete report"; fail=$((fail + 1)); }
# 12. messages: short, and --set takes exactly one value
check set-two-values 2 "the value must be one TOML value" -- "$FT" simulate "$P" --set "plant.m=4
foo=1" --out "$T/m4"
check nan-in-list 2 "trajectory.radius: must be finite \(got nan\)" -- "$FT" simulate "$P" --set "trajectory.radius=[0.4, nan]" --out "$T/m5"
# P = 1e308 runs, but its noise floors overflow: no verdict can be read (exit 1, "undetermined")
check big-P-undetermined 1 "UNDETERMINED: V or its noise floor is not finite" -- "$FT" simulate "$P" --set discrete.P=1e308 --tf 0.1 --out "$T/m6"
long=$(head -c 100000 /dev/zero | tr '\0' 'x')
out=$("$FT" simulate "$P" --set "plant.$long=1" --out "$T/m7" 2>&1); rc=$?
[ "$rc" = 2 ] && [ "${#out}" -lt 400 ] && pass=$((pass + 1)) || { echo "FAIL long key echoed whole (${#out} characters, rc $rc)"; fail=$((fail + 1)); }
# ---- the vehicle ([vehicle], [sensor]) -------------------------------------------------------
"$FT" simulate "$P" --set discrete.kl=1.0 --tf 1 --out "$T/veh0" >/dev/null 2>&1
"$FT" simulate "$P" --set discrete.kl=1.0 --tf 1 --set vehicle.m=4.0 --set "vehicle.J=[0.0820,0.0845,0.1377]" --set sensor.position_std=0 --out "$T/veh1" >/dev/null 2>&1
cmp -s "$T/veh0/trajectory.csv" "$T/veh1/trajectory.csv" && cmp -s "$T/veh0/summary.json" "$T/veh1/summary.json" \
  && pass=$((pass + 1)) || { echo "FAIL [vehicle] equal to [plant] is not byte-identical"; fail=$((fail + 1)); }
check vehicle-saturated 0 "" -- "$FT" simulate "$P" --set discrete.kl=1.0 --tf 1 --set vehicle.thrust_max=42 --out "$T/veh2"
python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['applied_inputs']; sys.exit(0 if a['max_thrust'] <= 42 and a['clipped_steps'] > 0 else 1)" "$T/veh2/summary.json" \
  && pass=$((pass + 1)) || { echo "FAIL saturation in summary.json"; fail=$((fail + 1)); }
check margins 0 "computation delay" -- "$FT" margins "$SRC/problems/paper-helix-tuned.toml" --json "$T/margins.json"
grep -q '"first_failing"' "$T/margins.json" && pass=$((pass + 1)) || { echo "FAIL margins json"; fail=$((fail + 1)); }
check margins-no-track 2 "does not track" -- "$FT" margins "$P"
check cvode-hold-force 0 "" -- "$FT" simulate "$P" --plant cvode --tf 0.2 --set cvode.hold=force --out "$T/cvf"
check continuous-mode-actuators 2 "continuous mode puts the law inside the ODE" -- "$FT" simulate "$P" --plant cvode --mode continuous --scheme continuous --set vehicle.delay_steps=1 --tf 0.2 --out "$T/cvm"
# ---- tuning against requirements ([[tune.requirement]]) ---------------------------------------
RQ="$SRC/problems/paper-helix-requirements.toml"
check req-tune 0 "max_torque <= 10 .* yes" -- "$FT" tune "$RQ" --out "$T/req.toml" --quiet
grep -q '^requirements_met = true' "$T/req.toml" && grep -q '^\[\[meta.requirement\]\]' "$T/req.toml" \
  && pass=$((pass + 1)) || { echo "FAIL requirements in the tuned file's [meta]"; fail=$((fail + 1)); }
"$FT" simulate "$T/req.toml" --out "$T/reqsim" >/dev/null 2>&1
python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if s['settling_time'] is not None and s['settling_time'] <= 1.5 and s['max_torque'] <= 10 and 0 <= s['min_thrust'] and s['max_thrust'] <= 78.48 else 1)" "$T/reqsim/summary.json" \
  && pass=$((pass + 1)) || { echo "FAIL the tuned requirements file re-simulated misses a requirement"; fail=$((fail + 1)); }
sed 's/^bound = 1.5 .*/bound = 0.05/' "$RQ" > "$T/infeasible.toml"
check req-infeasible 1 "requirements not met.*settling_time <= 0.05" -- "$FT" tune "$T/infeasible.toml" --max-evals 50 --out "$T/inf.toml" --quiet
grep -q '^requirements_met = false' "$T/inf.toml" && pass=$((pass + 1)) || { echo "FAIL infeasible tune's [meta]"; fail=$((fail + 1)); }
check req-sbplx 2 "cannot take inequality constraints" -- "$FT" tune "$RQ" --optimizer nlopt:LN_SBPLX --quiet
check req-ceres 2 "takes no constraints" -- "$FT" tune "$RQ" --optimizer ceres --quiet
sed '0,/^relation = "<="/s//relation = "=="/' "$RQ" > "$T/badrel.toml"
check req-bad-relation 2 "tune.requirement\[0\].relation.*for counts" -- "$FT" tune "$T/badrel.toml" --quiet
check pareto-one-goal 2 "two cost terms separated by a comma" -- "$FT" tune "$RQ" --pareto effort --quiet
check pareto-bad-goal 2 "unknown cost term \"speed\"" -- "$FT" tune "$RQ" --pareto effort,speed --quiet
check pareto 0 "3 points solved" -- "$FT" tune "$RQ" --pareto effort,settling --points 3 --max-evals 300 --out "$T/par" --quiet
[ -f "$T/par/MANIFEST.json" ] && [ "$(wc -l < "$T/par/pareto.csv")" -ge 2 ] && pass=$((pass + 1)) || { echo "FAIL pareto outputs"; fail=$((fail + 1)); }
check pareto-point-replays 0 "wrote" -- "$FT" simulate "$T/par/point_01.toml" --out "$T/parsim"
# a population requirement: its value is the upper Clopper-Pearson bound `campaign` reports
cat "$SRC/problems/paper-helix-campaign.toml" - > "$T/popreq.toml" <<'TOML'
[tune]
scheme = "discrete"
parameters = [ { name = "discrete.kl", lower = 0.05, upper = 1.0, scale = "log" } ]
[tune.cost]
position = 1.0
[[tune.requirement]]
figure = "failure_probability_upper"
relation = "<="
bound = 0.5
samples = 60
TOML
check req-population 0 "failure_probability_upper <= 0.5 \(\[campaign\], 60 samples\)" -- "$FT" tune "$T/popreq.toml" --optimizer nlopt:LN_COBYLA --max-evals 8 --out "$T/pop.toml" --quiet
check req-population-campaign 0 "" -- "$FT" campaign "$T/pop.toml" --samples 60 --threads 1 --out "$T/popc" --no-progress
python3 - "$T/pop.toml" "$T/popc/summary.json" <<'PY' && pass=$((pass + 1)) || { echo "FAIL population requirement value != campaign's upper bound"; fail=$((fail + 1)); }
import json, sys, re
meta = open(sys.argv[1]).read()
m = re.search(r'name = "failure_probability_upper[^"]*"\nvalue = ([^\n]+)', meta)
upper = json.load(open(sys.argv[2]))["failure_probability"]["upper"]
sys.exit(0 if m and abs(float(m.group(1)) - upper) <= 1e-15 * max(1.0, upper) else 1)
PY
python3 - "$T/popreq.toml" "$T/nocamp.toml" <<'PY'
import sys, re
s = open(sys.argv[1]).read()
out, skip = [], False
for line in s.splitlines():
    if line.startswith('['):
        skip = line.startswith('[campaign')
    if not skip:
        out.append(line)
open(sys.argv[2], 'w').write('\n'.join(out) + '\n')
PY
check req-population-no-campaign 2 "needs the population it is over: a \[campaign\] section" -- "$FT" tune "$T/nocamp.toml" --optimizer nlopt:LN_COBYLA --quiet
C="$SRC/problems/hover-attitude-certify.toml"
check certify-no-section 2 "no \[certify\] section" -- "$FT" certify "$P"
check certify-bad-region 2 "certify.region.r_x.*lower < upper" -- "$FT" certify "$C" --set "certify.region.r_x=[1,0]" --json "$T/badc.json"
[ -e "$T/badc.json" ] && { echo "FAIL certify-bad-region wrote $T/badc.json"; fail=$((fail + 1)); }
check certify-kl001 0 "counterexamples" -- "$FT" certify "$C" --set discrete.kl=0.01 --set certify.max_boxes=2000 --set certify.samples=2000 --set certify.counterexample_files=2 --out "$T/cert"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if j['counterexamples'] and j['fractions']['refuted'] > 0 and all(b['verdict'] in ('certified','refuted','excluded','undecided') for b in j['boxes']) else 1)" "$T/cert/certificate.json" \
  && pass=$((pass + 1)) || { echo "FAIL certify certificate.json"; fail=$((fail + 1)); }
[ -s "$T/cert/MANIFEST.json" ] && [ -s "$T/cert/counterexamples/ce-000.toml" ] && [ -s "$T/cert/data/slice_r_x_omega_x.csv" ] \
  && pass=$((pass + 1)) || { echo "FAIL certify --out files"; fail=$((fail + 1)); }
# the progress line (stderr, --progress: this is not a terminal) and none with --no-progress
check certify-progress 0 "certify: [0-9]+ boxes .*frontier [0-9]+, [0-9]+ s of at most 600 s" -- "$FT" certify "$C" --set certify.max_boxes=300 --progress --json "$T/cp.json"
out=$("$FT" certify "$C" --set certify.max_boxes=300 --json "$T/cp2.json" 2>&1 >/dev/null)
# (stderr may hold a sanitizer's report of its suppressions: only the progress line matters)
grep -q "certify: [0-9]* boxes" <<<"$out" && { echo "FAIL certify draws progress when stderr is not a terminal: $out"; fail=$((fail + 1)); } || pass=$((pass + 1))
check certify-fractions 0 "violated everywhere [0-9.]+ %\), excluded .* %, undecided .* %" -- "$FT" certify "$C" --set certify.max_boxes=300
check certify-ce-replays 0 "wrote" -- "$FT" simulate "$T/cert/counterexamples/ce-000.toml" --out "$T/cesim"
check certify-check 0 "certificate holds" -- "$FT" certify --check "$T/cert/certificate.json"
python3 - "$T/cert/certificate.json" "$T/tampered.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for b in j["boxes"]:
    if b["verdict"] == "refuted":
        b["verdict"] = "certified"
        break
json.dump(j, open(sys.argv[2], "w"))
PY
check certify-check-tampered 1 "does NOT hold" -- "$FT" certify --check "$T/tampered.json"
# plausibility warnings: printed naming the key, in summary.json's warnings[], an error with --strict
check warn-rate 0 "warning: .*scenario.Omega0: .*deg/s" -- "$FT" simulate "$P" --set "scenario.Omega0=[57.3,0,0]" --tf 0.5 --out "$T/warn"
python3 -c "import json,sys; w=json.load(open(sys.argv[1]))['warnings']; sys.exit(0 if [x['key'] for x in w] == ['scenario.Omega0'] else 1)" "$T/warn/summary.json" \
  || { echo "FAIL warn-rate: summary.json warnings"; fail=$((fail + 1)); }
check warn-strict 2 "scenario.Omega0: .*--strict" -- "$FT" simulate "$P" --set "scenario.Omega0=[57.3,0,0]" --strict --out "$T/strict"
[ -e "$T/strict" ] && { echo "FAIL warn-strict wrote $T/strict"; fail=$((fail + 1)); }
check warn-mass 2 "plant.J: the radius of gyration" -- "$FT" simulate "$P" --set plant.m=1200 --strict --out "$T/strict"
check warn-dt 2 "scenario.dt: dt = 10 s" -- "$FT" verify "$P" --set scenario.dt=10 --set scenario.tf=20 --strict
check warn-none 0 "" -- "$FT" simulate "$P" --strict --tf 0.5 --out "$T/nowarn"
python3 -c "import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))['warnings'] == [] else 1)" "$T/nowarn/summary.json" \
  || { echo "FAIL warn-none: summary.json warnings not empty"; fail=$((fail + 1)); }

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
