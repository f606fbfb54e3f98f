# simulate against the command line: every column of trajectory.csv to the last bit, and
# summary.json as a dict; failures are statuses, not exceptions.
import csv
import json

import numpy as np
import pytest

import ftstune
from conftest import cli

# trajectory.csv column groups -> Trajectory array names
GROUPS = {"k": ["k"], "t": ["t"], "b": ["b_x", "b_y", "b_z"], "v": ["v_x", "v_y", "v_z"],
          "b_d": ["bd_x", "bd_y", "bd_z"], "v_d": ["vd_x", "vd_y", "vd_z"],
          "R": [f"R_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)],
          "R_d": [f"Rd_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)],
          "Omega": ["Omega_x", "Omega_y", "Omega_z"], "Omega_d": ["Omegad_x", "Omegad_y", "Omegad_z"],
          "omega": ["omega_x", "omega_y", "omega_z"], "psi": ["psi_x", "psi_y", "psi_z"],
          "l": ["l_x", "l_y", "l_z"], "phi": ["phi_x", "phi_y", "phi_z"], "f": ["f"],
          "tau": ["tau_x", "tau_y", "tau_z"], "V_pos": ["V_pos"], "V_att": ["V_att"], "V_l": ["V_l"],
          "att_err": ["att_err"], "Phi": ["Phi"], "V_psi": ["V_psi"], "V_morse": ["V_morse"],
          "V_ct": ["V_ct"], "V": ["V"], "f_applied": ["f_applied"],
          "tau_applied": ["tau_applied_x", "tau_applied_y", "tau_applied_z"], "clipped": ["clipped"]}


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


def assert_bitwise(a, b, what):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, what
    diff = np.flatnonzero(a.view(np.int64) != b.view(np.int64))
    assert diff.size == 0, f"{what}: {diff.size} values differ, first at {diff[0]}: {a.flat[diff[0]]!r} vs {b.flat[diff[0]]!r}"


@pytest.mark.parametrize("scheme,plant,sets", [
    ("discrete", "lgvi", ["discrete.kl=0.5"]),
    ("continuous", "lgvi", []),
    ("discrete", "cvode", ["scenario.tf=1.0"]),
])
def test_simulate_equals_cli_files(src, tmp_path, scheme, plant, sets):
    args = ["simulate", "problems/paper-helix.toml", "--scheme", scheme, "--plant", plant, "--out", tmp_path]
    for s in sets:
        args += ["--set", s]
    cli(*args)
    csvcols = read_csv(tmp_path / "trajectory.csv")
    over = {s.split("=")[0]: float(s.split("=")[1]) for s in sets}
    tr = ftstune.simulate(ftstune.load("problems/paper-helix.toml", set=over), scheme=scheme, plant=plant)
    assert set(GROUPS) | {"k"} == set(tr.arrays)
    assert sum(len(c) for c in GROUPS.values()) == len(csvcols)  # every CSV column is in an array
    for name, cols in GROUPS.items():
        want = np.stack([csvcols[c] for c in cols], axis=-1)
        got = np.asarray(getattr(tr, name), dtype=np.float64).reshape(len(tr), -1)
        assert_bitwise(got, want, name)
    with open(tmp_path / "summary.json") as f:
        assert tr.summary == json.load(f)


def test_diverged_run_is_a_status(src):
    # a bound of 1 mm on the position error: the run from b0 = (1, 0, 0) leaves it at once
    p = ftstune.load("problems/paper-helix.toml", set={"scenario.b0": [0.5, 0.0, 0.0]})
    p.set("options.max_position_error", 0.6)
    tr = ftstune.simulate(p, scheme="continuous")
    assert tr.summary["status"] == "diverged"
    assert 0 <= tr.summary["failure_step"] < p.steps
    assert len(tr) == tr.summary["failure_step"] and len(tr.t) == len(tr)
    r = cli("simulate", "problems/paper-helix.toml", "--scheme", "continuous", "--set", "scenario.b0=[0.5,0,0]",
            "--set", "options.max_position_error=0.6", "--out", src / "build" / "pytest-diverged", check=False)
    assert r.returncode == 1 and f"at step {tr.summary['failure_step']}" in r.stdout


def test_bad_choices_raise_value_error():
    p = ftstune.load()
    with pytest.raises(ValueError, match="--scheme"):
        ftstune.simulate(p, scheme="nope")
    with pytest.raises(ValueError, match="--mode needs --plant cvode"):
        ftstune.simulate(p, mode="sampled")
