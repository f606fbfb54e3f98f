# tune, reproduce and verify from Python against the command line's files.
import json

import pytest

import ftstune
from conftest import cli


def test_tune_writes_the_cli_tuned_problem(src, tmp_path):
    args = ["problems/paper-helix-tune.toml", "--max-evals", "12", "--seed", "7", "--threads", "2"]
    cli("tune", *args, "--out", tmp_path / "cli.toml", "--json", tmp_path / "cli.json", "--quiet")
    seen = []
    p = ftstune.load("problems/paper-helix-tune.toml")
    r = ftstune.tune(p, max_evals=12, seed=7, threads=2, out=str(tmp_path / "py.toml"),
                     progress=lambda n, best, secs: seen.append((n, best)))
    assert (tmp_path / "py.toml").read_text() == (tmp_path / "cli.toml").read_text()
    assert r["tuned_toml"] == (tmp_path / "cli.toml").read_text()
    with open(tmp_path / "cli.json") as f:
        want = json.load(f)
    got = {k: v for k, v in r.items() if k not in ("tuned", "tuned_toml", "requirements", "requirements_met")}
    assert got == want
    assert r["final_cost"] <= r["initial_cost"]
    # the tuned problem is a complete problem: it simulates like the CLI's file
    a = ftstune.simulate(r["tuned"])
    b = ftstune.simulate(ftstune.load(str(tmp_path / "cli.toml")))
    assert (a.b == b.b).all()


def test_tune_progress_error_stops_and_raises(src):
    p = ftstune.load("problems/paper-helix-tune.toml")
    calls = []

    def boom(n, best, secs):
        calls.append(n)
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        ftstune.tune(p, max_evals=400, progress=boom)
    assert len(calls) == 1
    # the interrupt flag was cleared: a later call runs
    assert ftstune.tune(p, max_evals=3)["evaluations"] == 3


def test_tune_bad_input(src):
    with pytest.raises(ValueError, match=r"no \[tune\] section"):
        ftstune.tune(ftstune.load("problems/paper-helix.toml"))
    with pytest.raises(ValueError, match="LD_"):
        ftstune.tune(ftstune.load("problems/paper-helix-tune.toml"), optimizer="nlopt:LD_MMA")
    assert issubclass(ftstune.SolverError, RuntimeError)


def test_reproduce_equals_cli_json(src, tmp_path):
    cli("reproduce", "problems/paper-helix.toml", "--json", tmp_path / "study.json", "--quiet")
    with open(tmp_path / "study.json") as f:
        assert ftstune.reproduce(ftstune.load("problems/paper-helix.toml")) == json.load(f)


def test_verify_equals_cli_json(src, tmp_path):
    cli("verify", "problems/paper-helix.toml", "--no-cvode", "--json", tmp_path / "verify.json", "--quiet",
        "--attitudes", "6", "--seed", "3", "--s-max", "0.2", "--psi-max", "0.4", "--threads", "2")
    with open(tmp_path / "verify.json") as f:
        want = json.load(f)
    p = ftstune.load("problems/paper-helix.toml")
    got = ftstune.verify(p, cvode=False, attitudes=6, seed=3, s_max=0.2, psi_max=0.4, threads=2)
    assert got == want and len(got["runs"]) == 12
    basins = [r["convergence_over_SO3"] for r in got["runs"] if "convergence_over_SO3" in r]
    assert basins and all(b["count"] == 6 and b["seed"] == 3 and b["s_max"] == 0.2 for b in basins)
    assert all("claims" in r for r in got["runs"])
    with pytest.raises(ValueError, match="--psi-max"):
        ftstune.verify(p, psi_max=1.0)
    with pytest.raises(ValueError, match="--attitudes"):
        ftstune.verify(p, attitudes=-1)


def test_tolerance_equals_cli_json(src, tmp_path):
    cli("tolerance", "problems/paper-helix-tuned.toml", "--s-max", "0.1", "--psi-max", "0.5", "--random-runs", "4",
        "--json", tmp_path / "tol.json")
    with open(tmp_path / "tol.json") as f:
        want = json.load(f)
    p = ftstune.load("problems/paper-helix-tuned.toml")
    got = ftstune.tolerance(p, s_max=0.1, psi_max=0.5, random_runs=4)
    assert got == want and len(got["per_dt"]) == len(p.get("scenario.study"))
    with pytest.raises(ValueError, match="--psi-max"):
        ftstune.tolerance(p, s_max=0.1, psi_max=1.5)


def test_gap_equals_cli_json(src, tmp_path):
    cli("gap", "problems/paper-helix.toml", "--set", "scenario.study=[[0.05, 2.0]]", "--json", tmp_path / "gap.json",
        "--quiet")
    with open(tmp_path / "gap.json") as f:
        want = json.load(f)
    got = ftstune.gap(ftstune.load("problems/paper-helix.toml", set={"scenario.study": [[0.05, 2.0]]}))
    assert got == want and len(got["runs"]) == 2


def test_falsify_writes_the_cli_worst_case(src, tmp_path):
    cli("falsify", "problems/paper-helix-tuned.toml", "--objective", "final_error", "--budget", "40", "--seed", "2",
        "--set", "scenario.tf=2.0", "--out", tmp_path / "cli.toml")
    p = ftstune.load("problems/paper-helix-tuned.toml", set={"scenario.tf": 2.0})
    r = ftstune.falsify(p, objective="final_error", budget=40, seed=2, out=str(tmp_path / "py.toml"))
    assert (tmp_path / "py.toml").read_text() == (tmp_path / "cli.toml").read_text()
    assert r["search"]["x"].shape in ((12,), (15,)) and r["search_best_so_far"].ndim == 1
    # the worst case replays: final position + attitude error of its run is the objective found
    tr = ftstune.simulate(r["search"]["problem"])
    assert r["search"]["status"] == "ok" and tr.summary["status"] == "ok"
    s = tr.summary
    assert s["final_position_error"] + s["final_attitude_error"] == pytest.approx(r["search"]["objective"], rel=1e-12)
    with pytest.raises(ValueError, match="--budget"):
        ftstune.falsify(p, budget=0)


def test_certify_equals_cli_json(src, tmp_path):
    cli("certify", "problems/hover-attitude-certify.toml", "--set", "certify.max_boxes=300", "--threads", "2",
        "--json", tmp_path / "cert.json")
    with open(tmp_path / "cert.json") as f:
        want = json.load(f)
    got = ftstune.certify(ftstune.load("problems/hover-attitude-certify.toml", set={"certify.max_boxes": 300}),
                          threads=2)
    timing = ("seconds", "boxes_per_second")
    assert {k: v for k, v in got.items() if k not in timing} == {k: v for k, v in want.items() if k not in timing}
    assert got["boxes_evaluated"] == 300 and got["limits"]["hit_boxes"]
    with pytest.raises(ValueError, match=r"no \[certify\] section"):
        ftstune.certify(ftstune.load("problems/paper-helix.toml"))
