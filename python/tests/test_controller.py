# ftstune.Controller: the controller one step at a time. Stepping it along a trajectory the
# command line's simulate wrote (and along ftstune.simulate's arrays) gives f and tau bit for bit;
# the caller's reference window; errors as ControllerError with a status. And every section of
# a problem file settable from dicts and lists; FileNotFoundError for a missing file.
import csv

import numpy as np
import pytest

import ftstune
from conftest import SOURCE, cli

PAPER = str(SOURCE / "problems" / "paper-helix.toml")


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_stepping_along_simulates_file_gives_f_and_tau_bit_for_bit(tmp_path):
    out = tmp_path / "sim"
    cli("simulate", PAPER, "--set", "options.desired_attitude=lagged", "--out", out)
    c = ftstune.Controller(ftstune.load(PAPER, set={"options.desired_attitude": "lagged"}))
    rows = rows_of(out / "trajectory.csv")
    assert len(rows) == c.steps + 1 == 501
    for k, r in enumerate(rows):
        b = [float(r[f"b_{a}"]) for a in "xyz"]
        v = [float(r[f"v_{a}"]) for a in "xyz"]
        R = [[float(r[f"R_{i}{j}"]) for j in (1, 2, 3)] for i in (1, 2, 3)]
        Om = [float(r[f"Omega_{a}"]) for a in "xyz"]
        f, tau = c.step(k, b, v, R, Om)
        assert f == float(r["f"]), k
        assert list(tau) == [float(r[f"tau_{a}"]) for a in "xyz"], k
    d = c.diagnostics
    assert d["k"] == 500 and d["V_psi"] == float(rows[-1]["V_psi"]) and d["Rd"].shape == (3, 3)


@pytest.mark.parametrize("scheme", ["discrete", "continuous"])
def test_stepping_along_simulate_arrays_bit_for_bit(scheme):
    p = ftstune.load(str(SOURCE / "problems" / "quad-1kg-lemniscate.toml"))
    tr = ftstune.simulate(p, scheme=scheme)
    c = ftstune.Controller(p, scheme=scheme)
    f = np.empty(len(tr))
    tau = np.empty((len(tr), 3))
    for k in range(len(tr)):
        f[k], tau[k] = c.step(k, tr.b[k], tr.v[k], tr.R[k], tr.Omega[k])
    assert np.array_equal(f, tr.f) and np.array_equal(tau, tr.tau)
    # another scheme's controller does not reproduce it (the comparison can fail)
    other = ftstune.Controller(p, scheme="continuous" if scheme == "discrete" else "discrete")
    g, _ = other.step(0, tr.b[0], tr.v[0], tr.R[0], tr.Omega[0])
    assert g != tr.f[0]


def test_reference_window_and_errors():
    p = ftstune.load(PAPER, tf=0.2)
    tr = ftstune.simulate(p)
    c = ftstune.Controller(p)
    f0, tau0 = c.step(0, tr.b[0], tr.v[0], tr.R[0], tr.Omega[0])
    with pytest.raises(ftstune.ControllerError, match="out of order") as e:
        c.step(5, tr.b[5], tr.v[5], tr.R[5], tr.Omega[5])
    assert e.value.status == "order"
    with pytest.raises(ftstune.ControllerError, match="not a rotation") as e:
        c.step(1, tr.b[1], tr.v[1], 2 * tr.R[1], tr.Omega[1])
    assert e.value.status == "state"
    with pytest.raises(ftstune.ControllerError, match="horizon") as e:
        for k in range(1, 30):
            c.step(k, tr.b[min(k, 20)], tr.v[min(k, 20)], tr.R[min(k, 20)], tr.Omega[min(k, 20)])
    assert e.value.status == "horizon"
    with pytest.raises(ValueError, match="R: 9 numbers"):
        c.step(0, tr.b[0], tr.v[0], [1, 0, 0], tr.Omega[0])
    with pytest.raises(ValueError, match="scheme"):
        ftstune.Controller(p, scheme="pid")
    # the caller's window: a hover at b_d = 0 as a window equals a hover problem's controller
    h = ftstune.loads('[scenario]\ntrajectory = "hover"\ndt = 0.01\ntf = 0.2\nb0 = [0.5, -0.2, 0.1]\n'
                      '[trajectory]\npoint = [0.0, 0.0, 0.0]\n', name="hover")
    th = ftstune.simulate(h)
    ch = ftstune.Controller(h)
    zeros = np.zeros((3, 3))
    for k in range(len(th)):
        f, tau = ch.step_reference(k, th.b[k], th.v[k], th.R[k], th.Omega[k], bd=np.zeros((5, 3)), vd=zeros, ad=zeros)
        assert f == th.f[k] and np.array_equal(tau, th.tau[k])
    with pytest.raises(ftstune.ControllerError, match="reference.b") as e:
        bad = np.zeros((5, 3))
        bad[2, 1] = np.nan
        ch.step_reference(0, th.b[0], th.v[0], th.R[0], th.Omega[0], bd=bad, vd=zeros, ad=zeros)
    assert e.value.status == "reference"
    ch.reset()
    with pytest.raises(ftstune.ControllerError, match="no step has run"):
        ch.step(1, th.b[1], th.v[1], th.R[1], th.Omega[1])


def test_paths_and_types():
    import pathlib
    p = ftstune.load(pathlib.Path(PAPER))  # os.PathLike
    c = ftstune.Controller(pathlib.Path(PAPER))
    assert c.steps == p.steps
    with pytest.raises(TypeError, match="problem: an ftstune.Problem or a problem file's path"):
        ftstune.Controller(42)
    with pytest.raises(TypeError):
        ftstune.load(42)
    # an int beyond 64 bits is a number (the rule it breaks is named, not "must be a number")
    with pytest.raises(ValueError, match=r"discrete.kl: .*<= 1"):
        ftstune.load(PAPER, set={"discrete.kl": 10**30})


def test_missing_file_is_file_not_found():
    with pytest.raises(FileNotFoundError, match="no/such.toml"):
        ftstune.load("no/such.toml")
    with pytest.raises(FileNotFoundError):
        ftstune.Controller("no/such.toml")
    with pytest.raises(ValueError, match="discrete.kl"):
        ftstune.load(PAPER, set={"discrete.kl": 5.0})


def test_every_section_from_dicts_and_lists():
    p = ftstune.load(PAPER)
    p.set("tune", {
        "scheme": "discrete",
        "aggregate": "worst",
        "parameters": [{"name": "discrete.kl", "lower": 0.005, "upper": 1.0, "scale": "log"},
                       {"name": "discrete.Gamma", "lower": 0.001, "upper": 10.0}],
        "cost": {"effort": 1.0, "position": 0.0},
        "requirement": [{"figure": "settling_time", "relation": "<=", "bound": 1.5},
                        {"figure": "max_torque", "relation": "<=", "bound": 10.0}],
    })
    t = p.get("tune")
    assert t["aggregate"] == "worst"
    assert [q["name"] for q in t["parameters"]] == ["discrete.kl", "discrete.Gamma"]
    assert t["parameters"][0]["scale"] == "log"
    assert t["cost"]["effort"] == 1.0 and t["cost"]["position"] == 0.0
    assert [r["figure"] for r in t["requirement"]] == ["settling_time", "max_torque"]
    assert "[[tune.requirement]]" in p.to_toml()
    # the same through load(set=...), and the result reads back from its TOML
    q = ftstune.load(PAPER, set={"tune": {"parameters": [{"name": "discrete.kl", "lower": 0.005, "upper": 1.0}]},
                                 "campaign": {"samples": 123}})
    assert q.get("campaign.samples") == 123
    assert ftstune.loads(q.to_toml()).get("tune.parameters")[0]["name"] == "discrete.kl"
    # a nested dict merges like a dotted key: the file's other cost weights stay
    T = str(SOURCE / "problems" / "paper-helix-tune.toml")
    base = ftstune.load(T).get("tune.cost")
    for spelling in ({"tune": {"cost": {"position": 3.0}}}, {"tune": {"cost.position": 3.0}},
                     {"tune.cost": {"position": 3.0}}, {"tune.cost.position": 3.0}):
        cost = ftstune.load(T, set=spelling).get("tune.cost")
        assert cost == {**base, "position": 3.0}, spelling
    # [certify] from a dict
    c = ftstune.load(str(SOURCE / "problems" / "hover-attitude-certify.toml"))
    c.set("certify", {"max_depth": 40, "region": {"r_x": [-0.25, 0.25]}})
    assert c.get("certify.max_depth") == 40 and c.get("certify.region.r_x") == [-0.25, 0.25]
    # a bad value inside a dict names the key and the rule; the problem is unchanged
    with pytest.raises(ValueError, match="tune.parameters"):
        p.set("tune", {"parameters": [{"name": "discrete.nope", "lower": 0.1, "upper": 1.0}]})
    assert p.get("tune.parameters")[0]["name"] == "discrete.kl"
    # strings with quotes and backslashes arrive as written (TOML strings, escaped)
    with pytest.raises(ValueError, match=r'discrete\."k\\l'):
        p.set("tune", {"parameters": [{"name": 'discrete."k\\l', "lower": 0.1, "upper": 1.0}]})
    with pytest.raises(TypeError, match="keys must be str"):
        p.set("tune", {"cost": {1: 2.0}})
