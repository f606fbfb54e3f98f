# ftstune.campaign against `ftstune campaign`: summary.json as a dict, samples.csv as columns,
# the same directory when out is given; bad input raises ValueError naming the option.
import csv
import filecmp
import json
import os
import threading

import numpy as np
import pytest

import ftstune
from conftest import cli

PROBLEM = "problems/paper-helix-campaign.toml"


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli") / "c"
    cli("campaign", PROBLEM, "--samples", 64, "--seed", 7, "--out", d, "--no-progress", "--no-fsync")
    with open(d / "summary.json") as f:
        summary = json.load(f)
    with open(d / "samples.csv") as f:
        rows = list(csv.reader(f))
    return d, summary, rows


def test_summary_and_table_equal_the_cli(src, cli_run):
    _, summary, rows = cli_run
    r = ftstune.campaign(ftstune.load(PROBLEM), samples=64, seed=7, threads=2)
    table = r.pop("table")
    assert r.pop("status") == "complete" and r.pop("out") is None and r.pop("samples_computed") == 64
    assert r == summary
    header, body = rows[0], rows[1:]
    assert list(table) == header and len(body) == 64
    for i, name in enumerate(header):
        col = table[name]
        assert col.shape == (64,), name
        text = [row[i] for row in body]
        if name == "status":
            assert list(col) == text
        elif col.dtype == np.bool_:
            assert list(col) == [t == "1" for t in text], name
        elif col.dtype.kind in "iu":
            assert list(col) == [int(t) for t in text], name
        else:  # the file's numbers to the last bit
            want = np.array([float(t) for t in text])
            assert np.array_equal(col.view(np.int64), want.view(np.int64)), name
    assert table["seed"].dtype == np.uint64 and table["pass"].dtype == np.bool_
    assert int(np.sum(~table["pass"])) == summary["failures"]["overall"]


def test_out_writes_the_cli_directory(src, cli_run, tmp_path):
    d, _, _ = cli_run
    out = tmp_path / "py"
    r = ftstune.campaign(ftstune.load(PROBLEM), samples=64, seed=7, out=str(out), no_fsync=True)
    assert r["out"] == str(out)
    files = sorted(os.path.relpath(os.path.join(a, f), d) for a, _, fs in os.walk(d) for f in fs)
    assert files == sorted(os.path.relpath(os.path.join(a, f), out) for a, _, fs in os.walk(out) for f in fs)
    assert "samples.csv" in files and any(f.startswith("worst") for f in files)
    for f in files:
        if f != ".lock":
            assert filecmp.cmp(d / f, out / f, shallow=False), f
    with pytest.raises(ValueError, match="exists and is not a directory"):
        ftstune.campaign(ftstune.load(PROBLEM), samples=4, out=str(out / "summary.json"))


@pytest.mark.parametrize("kwargs,key", [({"samples": 0}, "--samples"), ({"seed": -1}, "--seed"),
                                        ({"threads": -1}, "--threads"), ({"shard": "2/1"}, "--shard"),
                                        ({"manifest_interval": -1.0}, "--manifest-interval")])
def test_bad_input_names_the_option(src, kwargs, key):
    with pytest.raises(ValueError, match=key):
        ftstune.campaign(ftstune.load(PROBLEM), **{"samples": 4, **kwargs})


def test_bad_campaign_key_and_no_section(src):
    with pytest.raises(ValueError, match="campaign.samples"):
        ftstune.load(PROBLEM, set={"campaign.samples": -3})
    with pytest.raises(ValueError, match=r"no \[campaign\] section"):
        ftstune.campaign(ftstune.load(), samples=4)


def test_progress_and_a_raising_callback(src):
    seen = []
    r = ftstune.campaign(ftstune.load(PROBLEM), samples=32, seed=3, threads=1,
                         progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (32, 32) and all(t == 32 for _, t in seen)
    assert r["samples"] == 32

    def stop(done, total):
        raise RuntimeError("stop here")
    with pytest.raises(RuntimeError, match="stop here"):
        ftstune.campaign(ftstune.load(PROBLEM), samples=2000, threads=1, progress=stop)


def test_campaign_releases_the_gil(src):
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.001)
    t = threading.Thread(target=tick)
    t.start()
    try:
        ftstune.campaign(ftstune.load(PROBLEM), samples=256, threads=1)
    finally:
        done.set()
        t.join()
    assert len(ticks) > 10


def test_simd_lanes_and_scalar_rollouts_give_the_same_table(src):
    a = ftstune.campaign(ftstune.load(PROBLEM), samples=45, seed=7, threads=2)
    b = ftstune.campaign(ftstune.load(PROBLEM), samples=45, seed=7, threads=1, simd=False)
    assert a["failure_probability"] == b["failure_probability"]
    assert set(a["table"]) == set(b["table"])
    for name, col in a["table"].items():
        assert (col == b["table"][name]).all() or name == "status" and list(col) == list(b["table"][name]), name
