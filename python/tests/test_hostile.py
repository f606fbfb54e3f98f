"""Hostile input, round two (issue 28), from Python: nesting that crashed the interpreter, and
Ctrl-C that waited for the call to end."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import ftstune


def test_deep_toml_and_deep_values_are_refused_not_fatal(src):
    with pytest.raises(ValueError, match="a key of more than 16 dotted parts|more than 10000"):
        ftstune.loads("[" + ".".join(["a"] * 50000) + "]\n")
    with pytest.raises(ValueError, match="a key of more than 16 dotted parts"):
        ftstune.loads("[" + ".".join(["a"] * 5000) + "]\n")
    with pytest.raises(ValueError, match="nested more than 16 deep"):
        ftstune.loads("[meta]\nx = " + "[" * 40000 + "]" * 40000 + "\n")
    # a multi-line string closed by four quotes must not hide the key after it (found by review)
    with pytest.raises(ValueError, match="dotted parts|more than 10000"):
        ftstune.loads('[meta]\nzz = """a""""\n[' + ".".join(["b"] * 100000) + "]\n")
    with pytest.raises(ValueError, match="plant.J"):
        ftstune.load("problems/paper-helix.toml", set={"plant.J": '["""a"""", {' + "a." * 100000 + "b=1}]"})
    deep = []
    for _ in range(50000):
        deep = [deep]
    with pytest.raises(ValueError, match="plant.m: lists nested more than 16 deep"):
        ftstune.load("problems/paper-helix.toml", set={"plant.m": deep})
    cyclic = []
    cyclic.append(cyclic)
    with pytest.raises(ValueError, match="nested more than 16 deep"):
        ftstune.load("problems/paper-helix.toml", set={"plant.J": cyclic})
    # the problem is still usable after the refusals
    assert ftstune.load("problems/paper-helix.toml").get("plant.m") == 4.0


INTERRUPTED_CALLS = {
    # each runs for minutes if not stopped
    "falsify": "ftstune.falsify(pp, budget=10**6)",
    "simulate_batch": "ftstune.simulate_batch(p20, Omega0=np.random.default_rng(1).normal(size=(4000, 3)), scheme='continuous')",
    "tune": "ftstune.tune(ftstune.load('problems/paper-helix-tune.toml'), max_evals=10**7, time_limit=600, "
            "multistart=500, out=OUT)",
    "simulate cvode": "ftstune.simulate(pp, plant='cvode')",
    "verify": "ftstune.verify(ftstune.load('problems/paper-helix.toml', set={'scenario.study': [[0.01, 2000]]}))",
    "certify": "ftstune.certify(ftstune.load('problems/hover-attitude-certify.toml', "
               "set={'certify.max_boxes': 10**7, 'certify.max_seconds': 600, 'discrete.kl': 0.01}))",
    "gap": "ftstune.gap(ftstune.load('problems/paper-helix.toml', set={'scenario.study': [[0.01, 3000]]}))",
}


@pytest.mark.parametrize("name", sorted(INTERRUPTED_CALLS))
def test_ctrl_c_stops_a_long_call_at_once(src, tmp_path, name):
    out = tmp_path / "tuned.toml"
    script = textwrap.dedent(f"""
        import sys, time
        import numpy as np
        import ftstune
        OUT = {str(out)!r}
        p = ftstune.load('problems/paper-helix.toml')
        pp = ftstune.load('problems/paper-helix.toml', tf=2000)
        p20 = ftstune.load('problems/paper-helix.toml', tf=20)
        print('ready', flush=True)
        t0 = time.monotonic()
        try:
            {INTERRUPTED_CALLS[name]}
            print('finished', flush=True)
        except KeyboardInterrupt:
            print('KeyboardInterrupt after %.2f s' % (time.monotonic() - t0), flush=True)
            sys.exit(42)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=src, stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ))
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.5)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    try:
        stdout, _ = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"{name}: still running 20 s after SIGINT")
    waited = time.monotonic() - sent
    assert proc.returncode == 42, stdout
    assert "KeyboardInterrupt" in stdout
    assert waited < 3, f"{name}: {waited:.1f} s from SIGINT to KeyboardInterrupt"
    assert not out.exists(), "tune(out=...) wrote its file although interrupted"
