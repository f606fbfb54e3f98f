# simulate_batch equals M single simulate calls; it releases the GIL.
import json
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
        for key in ("problem", "versions", "warnings"):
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


def test_batched_rollout_equals_scalar_path_with_failures():
    # more runs than lanes, a partial last chunk, and runs that diverge (the position bound):
    # the batched SIMD rollout (exact math) and the scalar one agree bit for bit, padding too
    p = ftstune.load(set={"scenario.tf": 1.5, "options.max_position_error": 1.05})
    M = 19
    rng = np.random.default_rng(4)
    b0 = np.array([1.0, 0.0, 0.0]) + rng.uniform(-0.3, 0.3, size=(M, 3))
    R0 = np.stack([rot(rng.normal(size=3), rng.uniform(0, 2.5)) for _ in range(M)])
    b0[M - 1] += [3.0, 0.0, 0.0]  # outside the bounds at t = 0 (no rows), in the partial last chunk
    fast = ftstune.simulate_batch(p, b0=b0, R0=R0, threads=2)
    slow = ftstune.simulate_batch(p, b0=b0, R0=R0, threads=1, simd=False)
    assert fast.engine.startswith("batched rollout") and slow.engine == "scalar rollout on 1 thread"
    statuses = {s["status"] for s in slow.summaries}
    assert "diverged" in statuses and "ok" in statuses, statuses
    assert np.array_equal(fast.rows, slow.rows)
    # rows after a run's end are padding: k = -1, NaN values, clipped False
    assert (slow.rows < p.steps + 1).any() and slow.rows[M - 1] == 0
    for i in range(M):
        n = slow.rows[i]
        assert np.array_equal(slow.arrays["k"][i, :n], np.arange(n)) and np.all(slow.arrays["k"][i, n:] == -1)
        assert np.all(np.isfinite(slow.arrays["b"][i, :n])) and not slow.arrays["clipped"][i, n:].any()
        for name, a in slow.arrays.items():  # every float column's tail (fill() pads each by its width)
            if a.dtype == np.float64:
                assert np.all(np.isnan(a[i, n:])), (i, name)
    for name, a in slow.arrays.items():
        b = fast.arrays[name]
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype == np.float64:
            assert np.array_equal(a.view(np.int64), b.view(np.int64)), name
        else:
            assert np.array_equal(a, b), name
    assert json.dumps(fast.summaries) == json.dumps(slow.summaries)  # NaN (no attitude error) == NaN
    # runs for one chunk of lanes keep one thread busy, and the engine says so
    assert ftstune.simulate_batch(p, b0=b0[:2], threads=2).engine.endswith("exact math on 1 thread")
    # the continuous scheme flies in lanes too, bitwise its scalar rollout
    ct_fast = ftstune.simulate_batch(p, b0=b0[:3], scheme="continuous")
    ct_slow = ftstune.simulate_batch(p, b0=b0[:3], scheme="continuous", simd=False)
    assert ct_fast.engine.startswith("batched rollout") and ct_slow.engine.startswith("scalar rollout")
    assert np.array_equal(ct_fast.arrays["b"].view(np.int64), ct_slow.arrays["b"].view(np.int64))
    assert np.array_equal(ct_fast.arrays["tau"].view(np.int64), ct_slow.arrays["tau"].view(np.int64))
