#!/usr/bin/env python3
"""The paper's closed loop (discrete FTS position law (47) and attitude law (80) on the LGVI
plant (15), predictive desired attitude, spec section 5) written in NumPy the way a control
researcher would write it without ftstune, checked against ftstune and timed against it.

  (a) plain NumPy, one rollout at a time, step by step (3-vectors and 3x3 matrices as small
      arrays, scalars as Python floats);
  (b) NumPy vectorised over M samples (state arrays of shape (M, 3) and (M, 3, 3), all samples
      in lock-step: the style of a batched simulator);
  (c) optionally (--solve-ivp) SciPy's solve_ivp for the continuous-time rigid body with the
      discrete laws held over each step (a zero-order hold; not ftstune's plant, so only timed).

Both (a) and (b) reproduce ftstune's trajectory of the problem (default problems/paper-helix.toml)
to rounding: the script asserts max |b - b_ftstune| and max |R - R_ftstune| over all rows are
below 1e-9 (and prints them) before it times anything.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_baseline.py [PROBLEM] [--tf T]
        [--repeats-scalar 3] [--repeats 7] [--M 1,64,1024] [--check-only]

Exactness: every 3x3 product and dot product is written as the sum in index order
((x0 y0 + x1 y1) + x2 y2), which is the order Eigen uses for these fixed-size products in
ftstune's double build (no FMA); the transcendental functions of (a) are the C library's
(math.pow, math.sin, ...), the same calls the C++ core makes. In (b) NumPy's own array
functions (np.power, np.sin, np.cos, np.arctan2: SIMD implementations on this CPU, differing
from the C library in the last bit for ~30-60 % of arguments) are used, as a batched NumPy
simulator would; the closed loop amplifies those last-bit differences (measured and printed).
"""
import argparse
import math
import os
import statistics
import sys
import time

try:
    import numpy as np
except ImportError:  # the pyenv interpreter first on PATH has no numpy: say so, don't crash
    print("python_baseline: numpy is not available for " + sys.executable + " (use /usr/bin/python3)")
    sys.exit(77)

import ftstune

TOL = 1e-9  # max abs difference of positions (m) and attitude entries vs ftstune


# ---------------------------------------------------------------------------------------------
# The model: the problem's plant, gains, options and reference, read through ftstune's Problem
# (the same values the C++ core uses), and the reference b_d(t_j) at t_j = j dt, j = 0..N+4.

class Model:
    def __init__(self, p):
        g = p.get
        for key, want in (("options.thrust", "norm"), ("options.desired_attitude", "predictive"),
                          ("options.coupling", "underactuated"), ("scenario.trajectory", "helix")):
            if g(key) != want:
                raise SystemExit(f"python_baseline: {key}: only {want!r} is implemented (got {g(key)!r})")
        self.m, self.grav = float(g("plant.m")), float(g("plant.g"))
        self.J = np.array(g("plant.J"), dtype=float)
        if self.J.shape == (3,):
            self.J = np.diag(self.J)
        self.J_inv = eigen_inverse3(self.J)
        self.dt = float(g("scenario.dt"))
        self.N = int(p.steps)
        self.pgain = float(g("discrete.p"))
        self.q = 1.0 - 1.0 / self.pgain
        P = np.array(g("discrete.P"), dtype=float)
        self.P = np.diag(P) if P.shape == (3,) else P
        self.beta, self.kappa = float(g("discrete.beta")), float(g("discrete.kappa"))
        self.kl, self.Gamma = float(g("discrete.kl")), float(g("discrete.Gamma"))
        self.K = [float(k) for k in g("discrete.K")]
        self.heading = np.array(g("options.heading"), dtype=float)
        center = [float(c) for c in g("trajectory.center")]
        rx, ry = (float(r) for r in g("trajectory.radius"))
        w, climb = float(g("trajectory.omega")), float(g("trajectory.climb"))
        # b_d(t) = center + [rx sin wt, ry cos wt, climb t] with the C library's sin/cos
        self.bd = np.array([[center[0] + rx * math.sin(w * (j * self.dt)),
                             center[1] + ry * math.cos(w * (j * self.dt)),
                             center[2] + climb * (j * self.dt)] for j in range(self.N + 5)])
        self.bd_list = self.bd.tolist()
        self.dtg = self.dt * self.grav  # (dt g) e3, as (15) and (47) group it
        self.x0 = (np.array(g("scenario.b0"), dtype=float), np.array(g("scenario.v0"), dtype=float),
                   np.array(g("scenario.R0"), dtype=float), np.array(g("scenario.Omega0"), dtype=float))


def eigen_inverse3(A):
    """A^-1 as Eigen computes it for a 3x3 matrix (cofactors times 1/det), so J^-1 has its bits."""
    def cof(i, j):
        i1, i2, j1, j2 = (i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3
        return A[i1, j1] * A[i2, j2] - A[i1, j2] * A[i2, j1]
    det = (cof(0, 0) * A[0, 0] + cof(1, 0) * A[1, 0]) + cof(2, 0) * A[2, 0]
    invdet = 1.0 / det
    return np.array([[cof(j, i) * invdet for j in range(3)] for i in range(3)])


# ---------------------------------------------------------------------------------------------
# (a) One rollout, step by step: vectors and matrices as Python lists of floats would be faster
# still, but this is the NumPy baseline: 3-vectors are length-3 arrays, 3x3 matrices (3, 3)
# arrays, products written out in index order.

def mv(A, x):        # A x
    return A[:, 0] * x[0] + A[:, 1] * x[1] + A[:, 2] * x[2]


def mtv(A, x):       # A^T x
    return A[0] * x[0] + A[1] * x[1] + A[2] * x[2]


def mm(A, B):        # A B
    return np.outer(A[:, 0], B[0]) + np.outer(A[:, 1], B[1]) + np.outer(A[:, 2], B[2])


def mtm(A, B):       # A^T B
    return np.outer(A[0], B[0]) + np.outer(A[1], B[1]) + np.outer(A[2], B[2])


def dot(x, y):
    return float(x[0] * y[0] + x[1] * y[1] + x[2] * y[2])


def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def pow_q(x, q):     # x^q, 0 for x <= 0
    return math.pow(x, q) if x > 0.0 else 0.0


def hat(w):          # eq (3)
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def so3_exp(w):      # Rodrigues, series below theta = 1e-4
    t2 = dot(w, w)
    if t2 < 1e-8:
        A = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        B = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    else:
        th = math.sqrt(t2)
        A, B = math.sin(th) / th, (1.0 - math.cos(th)) / t2
    W = hat(w)
    return (np.eye(3) + A * W) + B * mm(W, W)


def so3_log(R):      # rotation vector, angle in [0, pi)
    v = np.array([(R[2, 1] - R[1, 2]) / 2.0, (R[0, 2] - R[2, 0]) / 2.0, (R[1, 0] - R[0, 1]) / 2.0])
    s2 = dot(v, v)
    c = min(max(((R[0, 0] + R[1, 1]) + R[2, 2] - 1.0) / 2.0, -1.0), 1.0)
    if c > 0.0 and s2 < 1e-6:
        return v * (1.0 + s2 / 6.0 + 3.0 * s2 * s2 / 40.0)
    if c <= -0.99:
        raise ArithmeticError("so3_log: rotation near pi (not implemented in the baseline)")
    s = math.sqrt(s2)
    return v * (math.atan2(s, c) / s)


def z_K(Q, K, q):    # eq (60) of s_K (57)
    s = np.array([K[2] * Q[2, 1] - K[1] * Q[1, 2], K[0] * Q[0, 2] - K[2] * Q[2, 0], K[1] * Q[1, 0] - K[0] * Q[0, 1]])
    n2 = dot(s, s)
    return s / math.pow(n2, q) if n2 > 0.0 else np.zeros(3)


def position_law(M, j, b, v):
    """Discrete position law (37), (55) safe form, (47) at step j, then R_d (section 2.2)."""
    dt, bd = M.dt, M.bd
    b_err = b - bd[j]
    v_err = v - (bd[j + 1] - bd[j]) / dt
    b_err1 = b_err + dt * v_err
    vd1 = (bd[j + 2] - bd[j + 1]) / dt
    d = pow_q(dot(b_err, mv(M.P, b_err)), M.q)
    c = pow_q(dot(b_err1, mv(M.P, b_err1)), M.q)
    if not d > 0.0:
        raise ArithmeticError(f"position law (37) singular at step {j}")
    l = dt * v_err + M.beta * (b_err1 + b_err) / d                                  # (37)
    a = pow_q(dot(l, l), M.q)
    Lk = (a - M.kappa) / (a + M.kappa)                                              # (50)
    v_err_next = (Lk * c * l - 2.0 * M.beta * b_err1) / ((c + M.beta) * dt)         # (55)
    phi = M.m * (v + np.array([0.0, 0.0, M.dtg]) - vd1 - v_err_next) / dt           # (47)/dt
    n2 = dot(phi, phi)
    b3 = phi / math.sqrt(n2)
    cc = cross(b3, M.heading)
    b2 = cc / math.sqrt(dot(cc, cc))
    Rd = np.column_stack((cross(b2, b3), b2, b3))
    return phi, math.sqrt(n2), Rd


def translational(M, b, v, force):  # (15): b + dt v, v + dt g e3 - dt force / m
    return b + M.dt * v, v + np.array([0.0, 0.0, M.dtg]) - M.dt * force / M.m


def rollout_scalar(M, b0, v0, R0, Om0):
    """One closed-loop rollout; returns b (N+1, 3), R (N+1, 3, 3), Omega, v, f, tau."""
    N, dt, J, K, q = M.N, M.dt, M.J, M.K, M.q
    b_out, v_out = np.empty((N + 1, 3)), np.empty((N + 1, 3))
    R_out, Om_out = np.empty((N + 1, 3, 3)), np.empty((N + 1, 3))
    f_out, tau_out = np.empty(N + 1), np.empty((N + 1, 3))
    b, v, R, Om = b0.copy(), v0.copy(), R0.copy(), Om0.copy()
    s1 = s2 = None       # the predictions of the last step: the laws at steps k+1, k+2
    z_carry = Od_carry = None
    for k in range(N + 1):
        b_out[k], v_out[k], R_out[k], Om_out[k] = b, v, R, Om
        F = so3_exp(dt * Om)
        phi0, f0, Rd0 = s1 if s1 is not None else position_law(M, k, b, v)
        force = f0 * R[:, 2]
        # predictive desired attitude (docs/readings.md): the plant's own translational step twice
        R1 = mm(R, F)
        b_1, v_1 = translational(M, b, v, force)  # also the plant's next (b, v): no disturbance
        phi1, f1, Rd1 = s2 if s2 is not None else position_law(M, k + 1, b_1, v_1)
        b2, v2 = translational(M, b_1, v_1, f1 * R1[:, 2])
        s_new = position_law(M, k + 2, b2, v2)
        Rd2 = s_new[2]
        Omd = Od_carry if Od_carry is not None else so3_log(mtm(Rd0, Rd1)) / dt
        Omd1 = so3_log(mtm(Rd1, Rd2)) / dt
        Q = mtm(Rd0, R)
        Q1 = mtm(Rd1, R1)
        # discrete attitude law (80)
        omega = Om - mtv(Q, Omd)                                                   # (9)
        psi = omega + M.kl * (z_carry if z_carry is not None else z_K(Q, K, q))    # (63)
        a = pow_q(dot(psi, mv(J, psi)), q)
        Phi = (a - M.Gamma) / (a + M.Gamma)                                        # (69)
        z1 = z_K(Q1, K, q)
        Om_next = (Phi * psi - M.kl * z1) + mtv(Q1, Omd1)                          # (62), (79)
        u = mv(J, Om_next) - mtv(F, mv(J, Om))                                     # (80)
        tau = u / dt
        f_out[k], tau_out[k] = f0, tau
        if not (math.isfinite(f0) and np.isfinite(tau).all()):
            raise ArithmeticError(f"control input not finite at step {k}")
        if k == N:
            break
        # LGVI plant (15), no disturbance
        b, v = b_1, v_1
        R = R1
        Om = mv(M.J_inv, mtv(F, mv(J, Om)) + dt * tau)
        s1, s2 = (phi1, f1, Rd1), s_new
        z_carry, Od_carry = z1, Omd1
    return dict(b=b_out, v=v_out, R=R_out, Omega=Om_out, f=f_out, tau=tau_out)


# ---------------------------------------------------------------------------------------------
# (b) M rollouts in lock-step: (M, 3) and (M, 3, 3) arrays, the same expressions over a leading
# axis, NumPy's array functions for the transcendental ones.

def vmv(A, x):       # (M,3,3) (M,3) -> A x
    return A[:, :, 0] * x[:, 0, None] + A[:, :, 1] * x[:, 1, None] + A[:, :, 2] * x[:, 2, None]


def vmtv(A, x):      # A^T x
    return A[:, 0, :] * x[:, 0, None] + A[:, 1, :] * x[:, 1, None] + A[:, 2, :] * x[:, 2, None]


def vcmv(A, x):      # constant (3,3) A times (M,3) x
    return A[:, 0] * x[:, 0, None] + A[:, 1] * x[:, 1, None] + A[:, 2] * x[:, 2, None]


def vmm(A, B):       # A B
    return (A[:, :, 0, None] * B[:, None, 0, :] + A[:, :, 1, None] * B[:, None, 1, :]) + A[:, :, 2, None] * B[:, None, 2, :]


def vmtm(A, B):      # A^T B
    return (A[:, 0, :, None] * B[:, None, 0, :] + A[:, 1, :, None] * B[:, None, 1, :]) + A[:, 2, :, None] * B[:, None, 2, :]


def vdot(x, y):
    return x[:, 0] * y[:, 0] + x[:, 1] * y[:, 1] + x[:, 2] * y[:, 2]


def vcross(a, b):
    return np.stack((a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), axis=1)


def vpow_q(x, q):
    return np.where(x > 0.0, np.power(np.where(x > 0.0, x, 1.0), q), 0.0)


def vhat(w):
    W = np.zeros((w.shape[0], 3, 3))
    W[:, 0, 1], W[:, 0, 2], W[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    W[:, 1, 0], W[:, 2, 0], W[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    return W


def vso3_exp(w):
    t2 = vdot(w, w)
    small = t2 < 1e-8
    ts = np.where(small, 1.0, t2)
    th = np.sqrt(ts)
    A = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(th) / th)
    B = np.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, (1.0 - np.cos(th)) / ts)
    W = vhat(w)
    return (np.eye(3) + A[:, None, None] * W) + B[:, None, None] * vmm(W, W)


def vso3_log(R):
    v = np.stack(((R[:, 2, 1] - R[:, 1, 2]) / 2.0, (R[:, 0, 2] - R[:, 2, 0]) / 2.0,
                  (R[:, 1, 0] - R[:, 0, 1]) / 2.0), axis=1)
    s2 = vdot(v, v)
    c = np.clip(((R[:, 0, 0] + R[:, 1, 1]) + R[:, 2, 2] - 1.0) / 2.0, -1.0, 1.0)
    if np.any(c <= -0.99):
        raise ArithmeticError("so3_log: rotation near pi (not implemented in the baseline)")
    series = (c > 0.0) & (s2 < 1e-6)
    s = np.sqrt(np.where(series, 1.0, s2))
    factor = np.where(series, 1.0 + s2 / 6.0 + 3.0 * s2 * s2 / 40.0, np.arctan2(s, c) / s)
    return v * factor[:, None]


def vposition_law(M, j, b, v):
    dt, bd = M.dt, M.bd
    b_err = b - bd[j]
    v_err = v - (bd[j + 1] - bd[j]) / dt
    b_err1 = b_err + dt * v_err
    vd1 = (bd[j + 2] - bd[j + 1]) / dt
    d = vpow_q(vdot(b_err, vcmv(M.P, b_err)), M.q)
    c = vpow_q(vdot(b_err1, vcmv(M.P, b_err1)), M.q)
    if not np.all(d > 0.0):
        raise ArithmeticError(f"position law (37) singular at step {j}")
    l = dt * v_err + M.beta * (b_err1 + b_err) / d[:, None]
    a = vpow_q(vdot(l, l), M.q)
    Lk = (a - M.kappa) / (a + M.kappa)
    v_err_next = ((Lk * c)[:, None] * l - 2.0 * M.beta * b_err1) / ((c + M.beta) * dt)[:, None]
    phi = M.m * (v + np.array([0.0, 0.0, M.dtg]) - vd1 - v_err_next) / dt
    n = np.sqrt(vdot(phi, phi))
    b3 = phi / n[:, None]
    cc = vcross(b3, np.broadcast_to(M.heading, b3.shape))
    b2 = cc / np.sqrt(vdot(cc, cc))[:, None]
    Rd = np.stack((vcross(b2, b3), b2, b3), axis=2)
    return phi, n, Rd


def vtranslational(M, b, v, force):
    return b + M.dt * v, v + np.array([0.0, 0.0, M.dtg]) - M.dt * force / M.m


def rollout_vec(M, b0, v0, R0, Om0):
    """M rollouts in lock-step from (M,3), (M,3), (M,3,3), (M,3) initial states."""
    N, dt, J, K, q = M.N, M.dt, M.J, M.K, M.q
    S = b0.shape[0]
    b_out, v_out = np.empty((S, N + 1, 3)), np.empty((S, N + 1, 3))
    R_out, Om_out = np.empty((S, N + 1, 3, 3)), np.empty((S, N + 1, 3))
    f_out, tau_out = np.empty((S, N + 1)), np.empty((S, N + 1, 3))
    b, v, R, Om = b0.copy(), v0.copy(), R0.copy(), Om0.copy()
    s1 = s2 = z_carry = Od_carry = None
    for k in range(N + 1):
        b_out[:, k], v_out[:, k], R_out[:, k], Om_out[:, k] = b, v, R, Om
        F = vso3_exp(dt * Om)
        phi0, f0, Rd0 = s1 if s1 is not None else vposition_law(M, k, b, v)
        force = f0[:, None] * R[:, :, 2]
        R1 = vmm(R, F)
        b_1, v_1 = vtranslational(M, b, v, force)
        if s2 is not None:
            phi1, f1, Rd1 = s2
        else:
            phi1, f1, Rd1 = vposition_law(M, k + 1, b_1, v_1)
        b2, v2 = vtranslational(M, b_1, v_1, f1[:, None] * R1[:, :, 2])
        s_new = vposition_law(M, k + 2, b2, v2)
        Rd2 = s_new[2]
        Omd = Od_carry if Od_carry is not None else vso3_log(vmtm(Rd0, Rd1)) / dt
        Omd1 = vso3_log(vmtm(Rd1, Rd2)) / dt
        Q = vmtm(Rd0, R)
        Q1 = vmtm(Rd1, R1)
        omega = Om - vmtv(Q, Omd)
        psi = omega + M.kl * (z_carry if z_carry is not None else vz_K_safe(Q, K, q))
        a = vpow_q(vdot(psi, vcmv(J, psi)), q)
        Phi = (a - M.Gamma) / (a + M.Gamma)
        z1 = vz_K_safe(Q1, K, q)
        Om_next = (Phi[:, None] * psi - M.kl * z1) + vmtv(Q1, Omd1)
        u = vcmv(J, Om_next) - vmtv(F, vcmv(J, Om))
        tau = u / dt
        f_out[:, k], tau_out[:, k] = f0, tau
        if not (np.isfinite(f0).all() and np.isfinite(tau).all()):
            raise ArithmeticError(f"control input not finite at step {k}")
        if k == N:
            break
        b, v = b_1, v_1
        R = R1
        Om = vcmv(M.J_inv, vmtv(F, vcmv(J, Om)) + dt * tau)
        s1, s2 = (phi1, f1, Rd1), s_new
        z_carry, Od_carry = z1, Omd1
    return dict(b=b_out, v=v_out, R=R_out, Omega=Om_out, f=f_out, tau=tau_out)


def vz_K_safe(Q, K, q):
    """z_K (60), 0 where s_K = 0 (Q = I at the start)."""
    s = np.stack((K[2] * Q[:, 2, 1] - K[1] * Q[:, 1, 2], K[0] * Q[:, 0, 2] - K[2] * Q[:, 2, 0],
                  K[1] * Q[:, 1, 0] - K[0] * Q[:, 0, 1]), axis=1)
    n2 = vdot(s, s)
    pos = n2 > 0.0
    return np.where(pos[:, None], s / np.power(np.where(pos, n2, 1.0), q)[:, None], 0.0)


# ---------------------------------------------------------------------------------------------
# Checks against ftstune and timings.

def max_diff(ours, traj, i=None):
    """Max abs differences of b, R and (for information) Omega, f, tau against ftstune's arrays."""
    def ref(name):
        a = np.asarray(getattr(traj, name))
        return a if i is None else a[i]
    out = {}
    for name in ("b", "R", "Omega", "f", "tau"):
        r = ref(name)
        o = ours[name]
        if o.shape != r.shape:
            raise SystemExit(f"python_baseline: {name}: shape {o.shape} against ftstune's {r.shape}")
        out[name] = float(np.max(np.abs(o - r)))
    return out


def timed(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts)


def perturbed_b0(M, b0, seed):
    return b0 + np.random.default_rng(seed).uniform(-1e-3, 1e-3, (M, 3))  # b0 +- 1 mm


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problem", nargs="?", default=None, help="problem file (default: the paper problem)")
    ap.add_argument("--tf", type=float, default=None, help="horizon override (scenario.tf)")
    ap.add_argument("--M", default="1,64,1024", help="sample counts of the vectorised runs")
    ap.add_argument("--check-M", type=int, default=16, help="samples of (b) checked against simulate_batch")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the vectorised and ftstune batch timings")
    ap.add_argument("--repeats-scalar", type=int, default=3, help="repeats of the per-rollout NumPy timing")
    ap.add_argument("--repeats-ftstune", type=int, default=200, help="repeats of ftstune.simulate")
    ap.add_argument("--batch-M", type=int, default=1024, help="samples of the ftstune.simulate_batch timings")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--check-only", action="store_true", help="only the agreement checks (the ctest)")
    a = ap.parse_args()

    p = ftstune.load(a.problem, tf=a.tf) if a.problem else ftstune.load(tf=a.tf)
    M = Model(p)
    b0, v0, R0, Om0 = M.x0
    print(f"problem {p.source}: {M.N} steps, dt = {M.dt}, discrete scheme, predictive desired attitude, LGVI plant")
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}, ftstune module {ftstune.__file__}")

    # (a) against ftstune.simulate
    tr = ftstune.simulate(p)
    if tr.summary["status"] != "ok":
        raise SystemExit(f"python_baseline: ftstune's rollout failed: {tr.summary['status']}")
    da = max_diff(rollout_scalar(M, b0, v0, R0, Om0), tr)
    print("(a) per-rollout NumPy vs ftstune.simulate, max abs difference over all rows: "
          + ", ".join(f"{k} {v:.3e}" for k, v in da.items()))

    # (b) against simulate_batch (whose run i equals simulate with b0 = B0[i], tested there) and,
    # for sample 0, against ftstune.simulate of the problem with that b0
    Mc = a.check_M
    B0 = perturbed_b0(Mc, b0, a.seed)
    ones = lambda x: np.broadcast_to(x, (Mc,) + x.shape).copy()
    ours = rollout_vec(M, B0, ones(v0), ones(R0), ones(Om0))
    bt = ftstune.simulate_batch(p, b0=B0)
    if not np.all(bt.rows == M.N + 1):
        raise SystemExit("python_baseline: a run of ftstune.simulate_batch failed")
    db = max_diff(ours, bt)
    q = p.copy()
    q.set("scenario.b0", B0[0].tolist())
    db0 = max_diff({k: v[0] for k, v in ours.items()}, ftstune.simulate(q))
    print(f"(b) vectorised NumPy, M = {Mc} (b0 +- 1 mm, seed {a.seed}) vs ftstune.simulate_batch: "
          + ", ".join(f"{k} {v:.3e}" for k, v in db.items()))
    print("    sample 0 vs ftstune.simulate with that b0: " + ", ".join(f"{k} {v:.3e}" for k, v in db0.items()))
    worst = max(da["b"], da["R"], db["b"], db["R"], db0["b"], db0["R"])
    print(f"max_abs_diff_positions_attitudes={worst:.3e} (tolerance {TOL:g})")
    if not worst < TOL:
        print(f"python_baseline: FAILED: the NumPy loop differs from ftstune by {worst:.3e} > {TOL:g}")
        return 1
    if a.check_only:
        print("python_baseline: agreement checks passed")
        return 0

    # timings
    print(f"timings (time.perf_counter, median and min of the repeats; load average {os.getloadavg()})")
    rows = []

    def report(name, n_rollouts, reps, fn):
        fn()  # warm-up (and first-call allocations)
        med, mn = timed(fn, reps)
        rows.append((name, n_rollouts / med, n_rollouts / mn))
        print(f"  {name:58s} {n_rollouts / med:12.1f} rollouts/s median  {n_rollouts / mn:12.1f} best  "
              f"({med * 1e3:.3f} ms per call, {reps} repeats)", flush=True)
        return n_rollouts / med

    res = {}
    res["numpy"] = report("(a) NumPy, one rollout at a time", 1, a.repeats_scalar,
                          lambda: rollout_scalar(M, b0, v0, R0, Om0))
    for m in (int(x) for x in a.M.split(",")):
        Bm = perturbed_b0(m, b0, a.seed)
        x0 = (Bm, np.tile(v0, (m, 1)), np.tile(R0, (m, 1, 1)), np.tile(Om0, (m, 1)))
        reps = a.repeats if m <= 64 else max(1, min(a.repeats, 3))
        res[f"vec{m}"] = report(f"(b) NumPy vectorised, M = {m}", m, reps, lambda: rollout_vec(M, *x0))
    res["ftstune_scalar"] = report("ftstune.simulate (one rollout, Python call)", 1, a.repeats_ftstune,
                                   lambda: ftstune.simulate(p))
    Bb = perturbed_b0(a.batch_M, b0, a.seed)
    for threads in (1, 0):
        for simd in (False, True):
            r = report(f"ftstune.simulate_batch M = {a.batch_M}, simd={simd}, threads={threads}", a.batch_M,
                       a.repeats, lambda: ftstune.simulate_batch(p, b0=Bb, threads=threads, simd=simd))
            res[f"batch_t{threads}_{simd}"] = r
    print("engine (simd=True, threads=1): " + ftstune.simulate_batch(p, b0=Bb[:8], threads=1).engine)
    vec_key = "vec1024" if "vec1024" in res else [k for k in res if k.startswith("vec")][-1]
    print(f"numpy_rollouts_per_s={res['numpy']:.2f} numpy_vec_rollouts_per_s={res[vec_key]:.2f} "
          f"ftstune_scalar_rollouts_per_s={res['ftstune_scalar']:.1f} "
          f"ftstune_batch_rollouts_per_s={res['batch_t1_True']:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
