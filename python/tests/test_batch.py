# simulate_batch equals M single simulate calls; it releases the GIL.
import threading
import time

import numpy as np
import pytest

import ftstune


def rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_batch_equals_single_runs():
    p = ftstune.load(set={"discrete.kl": 0.5, "scenario.tf": 2.0})
    M = 4
    b0 = np.array([[1.0, 0.0, 0.0], [1.2, -0.1, 0.3], [0.8, 0.2, -0.2], [1.0, 0.5, 0.1]])
    R0 = np.stack([rot([0, 0, 1], 0.0), rot([1, 0, 0], 0.3), rot([0, 1, 1], -0.7), rot([1, 2, 3], 1.1)])
    W0 = np.array([[0, 0, 0], [0.1, 0, 0], [0, -0.2, 0.3], [0.5, 0.5, 0.5]])
    batch = ftstune.simulate_batch(p, b0=b0, R0=R0, Omega0=W0, threads=2)
    assert len(batch) == M and batch.b.shape == (M, p.steps + 1, 3) and batch.R.shape == (M, p.steps + 1, 3, 3)
    for i in range(M):
        q = p.copy()
        q.set("scenario.b0", b0[i])
        q.set("scenario.R0", R0[i])
        q.set("scenario.Omega0", W0[i])
        tr = ftstune.simulate(q)
        assert batch.rows[i] == len(tr)
        for name, a in tr.arrays.items():
            assert np.array_equal(batch.arrays[name][i, : len(tr)], a), (i, name)
        s = dict(tr.summary)
        for key in ("problem", "versions"):
            s.pop(key)
        assert batch.summaries[i] == s
    # v0 given alone: the other initial values are the problem's
    one = ftstune.simulate_batch(p, v0=np.zeros((1, 3)))
    assert np.array_equal(one.b[0], ftstune.simulate(p).b)


def test_batch_validation():
    p = ftstune.load(set={"scenario.tf": 0.5})
    with pytest.raises(ValueError, match=r"R0\[1\]: must be a rotation"):
        ftstune.simulate_batch(p, R0=np.stack([np.eye(3), 2 * np.eye(3)]))
    with pytest.raises(ValueError, match=r"b0\[0\]"):
        ftstune.simulate_batch(p, b0=np.array([[np.nan, 0, 0]]))
    with pytest.raises(ValueError, match=r"shape \(M, 3\)"):
        ftstune.simulate_batch(p, b0=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="Omega0: 3 states, others have 2"):
        ftstune.simulate_batch(p, b0=np.ones((2, 3)), Omega0=np.zeros((3, 3)))


def test_gil_released_during_long_call():
    p = ftstune.load(set={"discrete.kl": 0.5, "scenario.tf": 20.0})
    stamps, stop = [], threading.Event()

    def ticker():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    time.sleep(0.05)
    b0 = np.tile([1.0, 0.0, 0.0], (200, 1)) + np.linspace(0, 0.5, 200)[:, None]
    t0 = time.perf_counter()
    ftstune.simulate_batch(p, b0=b0, threads=1)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    inside = [s for s in stamps if t0 + 0.01 < s < t1 - 0.01]
    assert t1 - t0 > 0.1, "the call was too short to tell"
    # with the GIL held the ticker could not run at all during the call
    assert len(inside) >= 0.2 * (t1 - t0 - 0.02) / 0.0011, (len(inside), t1 - t0)
