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
check bad-dt 2 "scenario.tf" -- "$FT" simulate "$P" --dt 0 --out "$T/bad"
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
check reproduce 0 "Against the paper's Table 1" -- "$FT" reproduce "$P" --set scenario.study="[[0.01,0.2],[0.05,1.0]]" --json "$T/rep.json" --quiet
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
check report-no-gnuplot 0 "install the Debian package gnuplot-nox" -- env PATH=/nonexistent "$FT" report "$P" --set scenario.study="[[0.01,0.5]]" --out "$T/rep2" --quiet
[ -s "$T/rep2/report.md" ] && [ -s "$T/rep2/figures/trajectory3d.gp" ] && [ ! -e "$T/rep2/figures/trajectory3d.png" ] \
  && grep -q "gnuplot is not installed" "$T/rep2/report.md" && pass=$((pass + 1)) || { echo "FAIL report without gnuplot"; fail=$((fail + 1)); }
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
