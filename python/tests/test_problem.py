# load / loads / set / get: the same validation and messages as problem files and --set.
import numpy as np
import pytest

import ftstune
from conftest import cli


def test_set_rejects_bad_value_with_cli_message(src):
    p = ftstune.load("problems/paper-helix.toml")
    kl = p.get("discrete.kl")
    with pytest.raises(ValueError) as e:
        p.set("discrete.kl", -1.0)
    assert "discrete.kl" in str(e.value)
    assert p.get("discrete.kl") == kl and p.overrides == []  # unchanged
    r = cli("simulate", "problems/paper-helix.toml", "--set", "discrete.kl=-1.0", "--out", src / "build" / "pytest-x",
            check=False)
    assert r.returncode == 2
    assert r.stderr.strip() == "ftstune: error: " + str(e.value)


def test_load_set_and_loads_validation(src):
    with pytest.raises(ValueError, match="scenario.R0"):
        ftstune.load("problems/paper-helix.toml", set={"scenario.R0": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]})
    with pytest.raises(ValueError, match="bogus"):
        ftstune.load("problems/paper-helix.toml", set={"discrete.bogus": 1.0})
    text = open("problems/paper-helix.toml").read()
    with pytest.raises(ValueError, match=r"mytext.*plant\.m"):
        ftstune.loads(text.replace("m = 4.0", "m = -4.0"), name="mytext")
    with pytest.raises(FileNotFoundError, match="cannot open"):
        ftstune.load("no/such/file.toml")
    with pytest.raises(TypeError):
        ftstune.load("problems/paper-helix.toml", set={"discrete.kl": object()})


def test_set_get_round_trip(src):
    p = ftstune.load("problems/paper-helix.toml", set={"discrete.kl": 0.5})
    assert p.get("discrete.kl") == 0.5
    p.set("discrete.K", np.array([3.0, 2.0, 1.0]))
    assert p.get("discrete.K") == [3.0, 2.0, 1.0]
    p.set("options.thrust", "projection")
    assert p.get("options.thrust") == "projection"
    p.set("scenario.dt", 0.02)
    assert p.steps == round(p.get("scenario.tf") / 0.02)
    assert isinstance(p.get("plant"), dict) and p.get("plant")["m"] == 4.0
    with pytest.raises(ValueError, match="discrete.nokey"):
        p.get("discrete.nokey")
    q = ftstune.loads(p.to_toml(), name=p.source)
    assert q.to_dict() == p.to_dict()
    a, b = ftstune.simulate(p), ftstune.simulate(q)
    assert np.array_equal(a.b, b.b) and a.summary == b.summary


def test_dt_tf_like_cli(src):
    p = ftstune.load("problems/paper-helix.toml", dt=0.05, tf=2.0)
    assert p.steps == 40 and len(ftstune.simulate(p)) == 41
