"""The control laws of ``[law]`` (symbolic.law) for the NumPy reference
(:mod:`verify.sim.reference`), written independently of the generated C layer
(codegen/c/law.py): the same blocks, assembled here from the caller's callables.

For agent i with neighbours j (ascending j, as the harness hands them over),
g_ij = ∂V_ij/∂x_i, and the sign function σ = sgn, sat(·/ε) or tanh(·/ε):

* kernel dynamics single (placements ``paper``, ``pairwise``; Eq. usingleswarm):
  swarm_i = −α Σ_j g_ij − β_i σ(Σ_j g_ij)  (paper)  or  −β_i Σ_j σ(g_ij)  (pairwise);
* kernel dynamics double (the double integrator and ``extension``; Eq. uswarm):
  swarm_i = −Σ_j g_ij − α Σ_j (v_i − v_j) − β_i Σ_j σ(v_i − v_j), with v = z_i (the
  internal velocity) for ``extension``;
* ``weighted``: swarm_i ← A_i⁻¹ swarm_i (A_i = hessian(i, t, x_i), constant);
* u_i = swarm_i + φ_i(t, x_i, v_i); ``extension``: the applied input is z_i and
  dz_i/dt = that u_i;
* ``estimator`` / ``estimator-consensus``: :func:`_estimator_controls`;
* ``adaptive`` (per-edge gains): β_ij = z_i[off + j − 1] (off = m for extension, else 0)
  in place of β in edge (i, j)'s sign term, dβ_ij/dt = γ ‖a_ij‖₁ with a_ij the term's
  argument (v_i − v_j, or g_ij for pairwise), symmetric in (i, j); the own slot stays.
"""

from __future__ import annotations

import numpy as np


#: σ(q) of each smoothing block, written here by hand, independently of the block's
#: symbolic definition (symbolic.law.blocks): the oracle the differential tests compare
#: the generated C and symbolic.numeric against.  A new block's test adds its own.
ORACLES = {
    "sat": lambda q: np.where(np.abs(q) < 1.0, q, np.sign(q)),
    "tanh": np.tanh,
}


def smooth_fn(law):
    """sgn (sgn(0) = 0), or σ(·/ε) of the law's smoothing block (:data:`ORACLES`); NaN → 0."""
    eps = law.epsilon

    def sgn(a):
        return np.where(np.isnan(a), 0.0, np.sign(a))

    if law.smoothing is None:
        return sgn
    if law.smoothing not in ORACLES:
        raise KeyError(f"no hand-written oracle for smoothing block {law.smoothing!r} "
                       "(add it to verify.sim.reference_law.ORACLES)")
    sigma = ORACLES[law.smoothing]

    def smooth(a):
        q = np.asarray(a, dtype=float) / eps
        return np.where(np.isnan(q), 0.0, sigma(np.where(np.isnan(q), 0.0, q)))
    return smooth


def state_init(law, N: int, m: int, beta0: float) -> np.ndarray:
    """z_i(0) for every agent, shape (N, Z): extension 0, adaptive β_ij(0) = beta0."""
    z = np.zeros((N, law.state_dim(m, N)))
    if law.adaptive:
        z[:, law.beta_offset(m):] = beta0
    return z


def controls(law, dyn: int, t: float, x: np.ndarray, v: np.ndarray, z: np.ndarray,
             near: np.ndarray, init: np.ndarray, phi, potential_grad, hessian,
             alpha: float, beta: float, drive=None) -> tuple[np.ndarray, ...]:
    """(u, dz, ph, s, sabs, g) of every agent: u (N, m) applied inputs, dz (N, Z) =
    dz_i/dt, ph (N, m) the φ_i used, s = Σ_j g_ij and sabs = Σ_j |g_ij| (N, m), g (N, N, m)
    g_ij for each neighbour pair, 0 elsewhere (s, sabs, g: for counting sign switches).  ``dyn`` is the plant (1 single, 2 double); v the double integrator's
    velocities (ignored for the single integrator).  ``potential_grad(i, j, rel, initial)``
    is the pair's dV_ij/dx_i (0-based i, j: the pair's own d_ij)."""
    if law.placement in ESTIMATORS:
        if dyn == 2:
            return _estimator_controls_double(law, t, x, v, z, near, phi, hessian, drive,
                                              alpha, beta)
        return _estimator_controls(law, t, x, z, near, init, phi, potential_grad, hessian,
                                   alpha, beta)
    N, m = x.shape
    ext = law.placement == "extension"
    kd_double = dyn == 2 or ext
    vel = z[:, :m] if ext else (v if dyn == 2 else np.zeros((N, m)))
    sign = smooth_fn(law)
    u = np.zeros((N, m))
    ph = np.zeros((N, m))
    dz = np.zeros_like(z)
    s_all = np.zeros((N, m))
    sabs_all = np.zeros((N, m))
    g_all = np.zeros((N, N, m))
    for i in range(N):
        nb = np.nonzero(near[i])[0]
        off = law.beta_offset(m)
        ph[i] = phi(i + 1, t, x[i], vel[i])
        s = np.zeros(m)
        sig = np.zeros(m)
        sv = np.zeros(m)
        for j in nb:
            b_ij = float(z[i, off + j]) if law.adaptive else 1.0
            g = np.asarray(potential_grad(i, j, x[i] - x[j], bool(init[i, j])), dtype=float)
            s = s + g
            g_all[i, j] = g
            sabs_all[i] = sabs_all[i] + np.abs(g)
            if kd_double:
                rv = vel[i] - vel[j]
                sv = sv + rv
                sig = sig + (b_ij * sign(rv) if law.adaptive else sign(rv))
                if law.adaptive:
                    dz[i, off + j] = law.gamma * float(np.sum(np.abs(rv)))
            elif law.placement == "pairwise":
                sig = sig + (b_ij * sign(g) if law.adaptive else sign(g))
                if law.adaptive:
                    dz[i, off + j] = law.gamma * float(np.sum(np.abs(g)))
        s_all[i] = s
        b = 1.0 if law.adaptive else beta     # adaptive: the gains are inside sig
        if kd_double:
            swarm = -s - alpha * sv - b * sig
        else:
            if law.placement != "pairwise":
                sig = sign(s)
            swarm = -alpha * s - b * sig
        if law.weighted:
            A = np.asarray(hessian(i + 1, t, x[i]), dtype=float).reshape(m, m)
            swarm = np.linalg.solve(A, swarm)
        out = swarm + ph[i]
        if ext:
            dz[i, :m] = out
            u[i] = z[i, :m]
        else:
            u[i] = out
    return u, dz, ph, s_all, sabs_all, g_all


#: the estimator placements, and whether each also estimates the centre
ESTIMATORS = {"estimator": True, "estimator-consensus": False}


def _estimator_controls(law, t, x, z, near, init, phi, potential_grad, hessian, alpha, beta):
    """The estimator laws, by hand: agent i's estimate is ŷ_i = z_i + (c_i if centre,
    H_i(c_i)[upper triangle], −H_i(c_i) φ_i(c_i)) with c_i = x_i + z_i[:m] (the centre
    estimate, ``estimator``) or x_i (``estimator-consensus``); dz_i = −β Σ_j σ(ŷ_i − ŷ_j);
    u_i = −α s_i + Ĥ_i⁻¹(−p̂_i) (np.linalg.solve), s_i = Σ_j ∂V_ij/∂x_i or Σ_j (x_i − x_j)."""
    N, m = x.shape
    centre = ESTIMATORS[law.placement]
    sign = smooth_fn(law)
    iu = np.triu_indices(m)
    yhat = np.zeros_like(z)
    for i in range(N):
        c = x[i] + z[i, :m] if centre else x[i]
        H = np.asarray(hessian(i + 1, t, c), dtype=float).reshape(m, m)
        p = -H @ np.asarray(phi(i + 1, t, c, np.zeros(m)), dtype=float)
        yhat[i] = z[i] + np.concatenate(([c - z[i, :m]] if centre else []) + [H[iu], p])
    h0 = m if centre else 0
    p0 = h0 + len(iu[0])
    u = np.zeros((N, m))
    dz = np.zeros_like(z)
    ph = np.zeros((N, m))
    s_all = np.zeros((N, m))
    sabs_all = np.zeros((N, m))
    g_all = np.zeros((N, N, m))
    for i in range(N):
        s = np.zeros(m)
        for j in np.nonzero(near[i])[0]:
            dz[i] = dz[i] - beta * sign(yhat[i] - yhat[j])
            g = (x[i] - x[j] if not centre else
                 np.asarray(potential_grad(i, j, x[i] - x[j], bool(init[i, j])), dtype=float))
            s = s + g
            g_all[i, j] = g
            sabs_all[i] = sabs_all[i] + np.abs(g)
        s_all[i] = s
        Hh = np.zeros((m, m))
        Hh[iu] = yhat[i, h0:p0]
        Hh = Hh + np.triu(Hh, 1).T
        with np.errstate(all="ignore"):
            ph[i] = np.linalg.solve(Hh, -yhat[i, p0:])
        u[i] = -alpha * s + ph[i]
    return u, dz, ph, s_all, sabs_all, g_all


def _estimator_controls_double(law, t, x, v, z, near, phi, hessian, drive, alpha, beta):
    """``estimator-consensus`` on a double integrator, by hand: ŷ_i = z_i + (H_i(x_i)
    upper triangle, q_i(x_i, v_i)) with ``drive(i, t, x_i, v_i)`` = q_i; dz_i = −β Σ_j
    σ(ŷ_i − ŷ_j); u_i = −Σ_j (x_i − x_j) − α Σ_j (v_i − v_j) + Ĥ_i⁻¹(−q̂_i)."""
    if drive is None:
        raise ValueError("the double integrator's estimator law needs drive(i, t, x, v)")
    N, m = x.shape
    sign = smooth_fn(law)
    iu = np.triu_indices(m)
    p0 = len(iu[0])
    yhat = np.zeros_like(z)
    for i in range(N):
        H = np.asarray(hessian(i + 1, t, x[i]), dtype=float).reshape(m, m)
        yhat[i] = z[i] + np.concatenate([H[iu], np.asarray(drive(i + 1, t, x[i], v[i]),
                                                           dtype=float)])
    u, dz, ph = np.zeros((N, m)), np.zeros_like(z), np.zeros((N, m))
    s_all, sabs_all, g_all = np.zeros((N, m)), np.zeros((N, m)), np.zeros((N, N, m))
    for i in range(N):
        s, w = np.zeros(m), np.zeros(m)
        for j in np.nonzero(near[i])[0]:
            dz[i] = dz[i] - beta * sign(yhat[i] - yhat[j])
            s = s + (x[i] - x[j])
            w = w + (v[i] - v[j])
            g_all[i, j] = x[i] - x[j]
            sabs_all[i] = sabs_all[i] + np.abs(x[i] - x[j])
        s_all[i] = s
        Hh = np.zeros((m, m))
        Hh[iu] = yhat[i, :p0]
        Hh = Hh + np.triu(Hh, 1).T
        with np.errstate(all="ignore"):
            ph[i] = np.linalg.solve(Hh, -yhat[i, p0:])
        u[i] = -s - alpha * w + ph[i]
    return u, dz, ph, s_all, sabs_all, g_all
