# The documented shapes and dtypes; arrays are read-only views that keep their run alive: they
# outlive their trajectory and problem, and a later run never writes into them.
import gc

import numpy as np

import ftstune

SHAPES = {1: ["t", "f", "V", "V_pos", "V_att", "V_l", "att_err", "Phi", "V_psi", "V_morse", "V_ct", "f_applied"],
          3: ["b", "v", "b_d", "v_d", "Omega", "Omega_d", "omega", "psi", "l", "phi", "tau", "tau_applied"],
          9: ["R", "R_d"]}


def test_shapes_and_dtypes():
    p = ftstune.load()
    tr = ftstune.simulate(p)
    n = p.steps + 1
    assert len(tr) == n
    for w, names in SHAPES.items():
        for name in names:
            a = getattr(tr, name)
            assert a.dtype == np.float64, name
            assert a.shape == {1: (n,), 3: (n, 3), 9: (n, 3, 3)}[w], name
            assert not a.flags.writeable, name
    assert tr.k.dtype == np.int64 and np.array_equal(tr.k, np.arange(n))
    assert tr.clipped.dtype == np.bool_ and tr.clipped.shape == (n,)
    assert np.allclose(tr.t, np.arange(n) * p.get("scenario.dt"), rtol=0, atol=1e-12)
    # R[k] is a rotation (R^T R = I), V = V_pos + V_att
    RtR = np.einsum("kji,kjl->kil", tr.R, tr.R)
    assert np.max(np.abs(RtR - np.eye(3))) < 1e-12
    assert np.array_equal(tr.V, tr.V_pos + tr.V_att)


def test_trajectory_outlives_problem():
    def run():
        p = ftstune.load(set={"discrete.kl": 0.5})
        return ftstune.simulate(p)
    tr = run()
    gc.collect()
    copies = {k: np.array(v, copy=True) for k, v in tr.arrays.items()}
    # reuse the freed memory: more problems and runs, different values
    junk = [ftstune.simulate(ftstune.load(set={"discrete.kl": 0.1 + 0.2 * i})) for i in range(3)]
    del junk
    gc.collect()
    for k, v in tr.arrays.items():
        assert np.array_equal(v, copies[k]), k


def test_array_outlives_its_trajectory():
    # only the array is kept: its run must stay alive (not go back to the problem's cache and
    # be overwritten by the next simulate of the same problem)
    p = ftstune.load(set={"discrete.kl": 0.5})
    b = ftstune.simulate(p).b
    R = ftstune.simulate(p).R
    gc.collect()
    want_b, want_R = np.array(b, copy=True), np.array(R, copy=True)
    p.set("discrete.kl", 0.1)
    others = [ftstune.simulate(p) for _ in range(3)]
    assert not np.array_equal(others[0].b, want_b)
    del p, others
    gc.collect()
    assert np.array_equal(b, want_b) and np.array_equal(R, want_R)
    assert b.base is not None and not b.flags.writeable
    # a copy is an ordinary C-contiguous array
    c = np.ascontiguousarray(b)
    assert c.flags.c_contiguous and np.array_equal(c, want_b)


def test_rerun_on_same_problem_leaves_earlier_trajectory():
    # simulate reuses the problem's workspace: an earlier trajectory must not see the new run
    p = ftstune.load(set={"discrete.kl": 0.5})
    tr1 = ftstune.simulate(p)
    want = {k: np.array(v, copy=True) for k, v in tr1.arrays.items()}
    p.set("discrete.kl", 0.1)
    tr2 = ftstune.simulate(p)
    assert not np.array_equal(tr2.b, want["b"])
    for k, v in tr1.arrays.items():
        assert np.array_equal(v, want[k]), k
    assert tr1.summary["problem"]["discrete"]["kl"] == 0.5 and tr2.summary["problem"]["discrete"]["kl"] == 0.1


def test_concurrent_simulate_on_one_problem():
    import threading
    p = ftstune.load(set={"discrete.kl": 0.5})
    ref = ftstune.simulate(p)
    bad = []

    def work():
        for _ in range(15):
            tr = ftstune.simulate(p)
            if not (np.array_equal(tr.b, ref.b) and np.array_equal(tr.R, ref.R) and tr.summary == ref.summary):
                bad.append(1)

    ths = [threading.Thread(target=work) for _ in range(4)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    assert not bad


def test_summary_made_late_is_of_its_own_run():
    # the summary is made from the run's rows when first read: runs in between (on the same
    # problem, changed, whose workspaces are reused) must not change it
    p = ftstune.load(set={"discrete.kl": 0.5})
    early = ftstune.simulate(p)
    want_b = np.array(early.b, copy=True)
    p.set("discrete.kl", 0.1)
    for _ in range(3):
        tr = ftstune.simulate(p)
        assert tr.summary["problem"]["discrete"]["kl"] == 0.1
        del tr
    p.set("scenario.tf", 5.0)
    later = ftstune.simulate(p)
    assert len(later) == p.steps + 1
    fresh = ftstune.simulate(ftstune.load(set={"discrete.kl": 0.5}))
    assert early.summary == fresh.summary and early.summary["problem"]["discrete"]["kl"] == 0.5
    assert early.summary["dV_max"] != later.summary["dV_max"]
    assert np.array_equal(early.b, want_b)
