"""Independent NumPy reference of the closed loop, to check the C harness against.

`simulate_reference` shares no numerics with sim.c: all-pairs distances with NumPy
(O(N^2) per step, meant for small swarms), the controller of Eq. (usingleswarm) /
Eq. (uswarm) assembled in Python from the caller's `phi` and `potential_grad`
callables (e.g. lambdified SymPy terms, or hand-written NumPy), and for the coupled
implicit sign step a different solver (accelerated projected gradient on the dual,
where sim.c uses projected Gauss-Seidel; both converge to the same unique v+).

It follows the same conventions as the harness, so the two can be compared array by
array: steps t_k = k dt (k < n_steps), t_{n_steps} = t_end with n_steps =
ceil(t_end/dt - 1e-9); neighbours ||x_i - x_j|| < R handed over in ascending j;
initial pairs (r < R at t = 0) always use the barrier potential (initial=True); the
same Euler / semi-implicit Euler update; failure checks in the same order (non-finite
x/v, collision r <= collision_tol, initial pair at r >= R, non-finite u); the same
records (see verify.sim.trajectory).

Computed diagnostics: t, x, v, min_distance, edges_lost, max_phi_l1, pi_phi_norm,
sign_switches, edges always; W only if `potential(rel, initial) -> float` is given
(zeros otherwise); W1 only if `grad(i, t, x_i)` is given, and for the double integrator
also `S(i, t, x_i, v_i)` (zeros otherwise): `S` is S_i as printed in the proof of Theorem
theoremswarmdouble (NAME_S), and W1 uses the corrected S_i = -S(i, ...) as sim.c does
(W1 = 1/2||sum grad f_j||^2 + 1/2||sum v_j + sum S(j, ...)||^2; `tvswarm check` refutes the
printed sign).

Laws (`law`, a symbolic.law.Law; issue 12): every block is assembled here in Python
(verify.sim.reference_law), Euler only, with the per-agent law state z_i integrated by
explicit Euler z += h dz from the same step's values as x, as sim.c built with
-DTVS_LAW does.  `phi` is then the law's kernel phi (extension: the double integrator's,
called with the internal velocity z_i; the records' max_phi_l1 / pi_phi_norm use
phi(i, t, x_i, 0) as sim.c does for a single-integrator plant); `weighted` needs
`hessian(i, t, x_i)`.  Sign switches: extension counts them on z_i - z_j (as the double
integrator on v_i - v_j); pairwise on g_ij = dV_ij/dx_i per pair i < j and
component (the law's own sign arguments), as sim.c with -DTVS_LAW_PAIRWISE.  The law state's records are `extra["law_state"]` (K, N, Z).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from symbolic.geometry import components
from symbolic.law import Law

from . import reference_law

from .trajectory import (STATUS_COLLISION, STATUS_EDGE_LOST, STATUS_NONFINITE,
                         STATUS_OK, Trajectory, coincident_error,
                         disconnected_error, failure_message)

PhiFn = Callable[[int, float, np.ndarray, np.ndarray], np.ndarray]
PotGradFn = Callable[[np.ndarray, bool], np.ndarray]

_SWITCH_FLOOR = 1e-9   # as TVS_SWITCH_FLOOR in sim.c (counting only)
_DUAL_TOL = 1e-14
_DUAL_MAX_ITER = 200_000


def num_steps(t_end: float, dt: float) -> int:
    """Same rule as tvs_num_steps in sim.c."""
    return max(1, math.ceil(t_end / dt - 1e-9))


def _distances(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rel = x[:, None, :] - x[None, :, :]
    r2 = np.zeros(rel.shape[:2])
    for d in range(x.shape[1]):
        r2 = r2 + rel[..., d] * rel[..., d]
    return rel, np.sqrt(r2)


def _dV(potential_grad: PotGradFn, rel: np.ndarray, initial: bool) -> tuple[float, float]:
    """V'(r) = (dV/dx_i . rel)/r and r, from the gradient callable."""
    g = np.asarray(potential_grad(rel, initial), dtype=float)
    s = 0.0
    r2 = 0.0
    for d in range(rel.shape[0]):
        s += g[d] * rel[d]
        r2 += rel[d] * rel[d]
    r = math.sqrt(r2)
    return s / r, r


def _kappa_term(potential_grad: PotGradFn, rel: np.ndarray, initial: bool, R: float) -> float:
    """max(|V''|, |V'|/r), V'' by a central difference in r (as documented in sim.c)."""
    dv, r = _dV(potential_grad, rel, initial)
    delta = 0.5 * (R - r) / r
    if not delta < 1e-5:
        delta = 1e-5
    dvp, rp = _dV(potential_grad, rel * (1.0 + delta), initial)
    dvm, rm = _dV(potential_grad, rel * (1.0 - delta), initial)
    return max(abs((dvp - dvm) / (rp - rm)), abs(dv) / r)


def _dual_prox(z: np.ndarray, ei: np.ndarray, ej: np.ndarray, hb: float,
               sigma0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """v+ = argmin_v 1/2||v - z||^2 + hb sum_e ||v_i - v_j||_1 (per component), by
    FISTA with adaptive restart on the dual over sigma in [-1, 1]^(E x m), through the
    dense incidence matrix (np.add.at cost 1.5x more per iteration).  Returns (v+, sigma)."""
    N = z.shape[0]
    if ei.size == 0:
        return z.copy(), sigma0
    cols = np.arange(ei.size)
    D = np.zeros((N, ei.size))          # incidence: (D sigma)_i = sum_e [i = e_i] - [i = e_j]
    D[ei, cols] = 1.0
    D[ej, cols] = -1.0
    Dt = np.ascontiguousarray(D.T)      # (Dt v)_e = v_{e_i} - v_{e_j}
    lam = float(np.linalg.eigvalsh(D @ Dt)[-1])   # largest eigenvalue of the Laplacian
    step = 1.0 / (hb * lam)
    sig = np.clip(sigma0, -1.0, 1.0)
    y = sig.copy()
    tk = 1.0
    for _ in range(_DUAL_MAX_ITER):
        vy = z - hb * (D @ y)
        new = np.clip(y + step * (Dt @ vy), -1.0, 1.0)
        if float(np.sum((y - new) * (new - sig))) > 0.0:
            # adaptive restart (O'Donoghue & Candes 2015): the momentum points uphill,
            # so drop it and take a plain projected-gradient step from sig
            tk, y = 1.0, sig
            new = np.clip(y + step * (Dt @ (z - hb * (D @ y))), -1.0, 1.0)
        t_next = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * tk * tk))
        change = float(np.max(np.abs(new - sig)))
        y = new + ((tk - 1.0) / t_next) * (new - sig)
        sig, tk = new, t_next
        if change < _DUAL_TOL:
            break
    return z - hb * (D @ sig), sig


def simulate_reference(phi: PhiFn, potential_grad: PotGradFn, x0, v0, t_end: float, dt: float,
                       record_every: int, alpha: float, beta: float, R: float, dynamics,
                       grad: Callable | None = None, S: Callable | None = None,
                       potential: Callable | None = None, *, integrator: str = "euler",
                       collision_tol: float | None = None, d: float | None = None,
                       law: Law | None = None, hessian: Callable | None = None,
                       beta0: float | None = None, spacing=None,
                       drive: Callable | None = None) -> Trajectory:
    """Simulate Eq. (usingleswarm) (dynamics 1/"single") or Eq. (uswarm) (2/"double").

    phi(i, t, x_i, v_i) -> (m,) with i 1-based (v_i = 0 for the single integrator);
    potential_grad(rel, initial) -> dV_ij/dx_i (m,) with rel = x_i - x_j.
    spacing: None (every pair has the callables' one d), or the N x N table of d_ij
    (``Swarm.spacing_matrix``); then ``potential_grad`` and ``potential`` are called as
    f(rel, initial, d_ij) (e.g. :class:`verify.sim.pair_terms.PairTerms`), and W sums
    each far pair's own constant V_ij.
    collision_tol defaults to 1e-9 * d (the harness default), so give one of them.
    integrator: "euler", "implicit-sgn" or "implicit-sgn-coupled" (as the harness).
    law: a non-default symbolic.law.Law runs that law (module docstring; "euler" only);
    beta0 is beta_i(0) of law adaptive (default beta, as NAME_state_init's NAME_BETA);
    drive(i, t, x_i, v_i) is the double integrator's estimator signal q_i (law
    estimator-consensus on a double integrator).
    Floating-point overflow is not warned about: it ends the run as status "nonfinite".
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _simulate(phi, potential_grad, x0, v0, t_end, dt, record_every, alpha, beta,
                         R, dynamics, grad, S, potential, integrator, collision_tol, d,
                         law, hessian, beta0, spacing, drive)


def _simulate(phi, potential_grad, x0, v0, t_end, dt, record_every, alpha, beta, R, dynamics,
              grad, S, potential, integrator, collision_tol, d, law=None, hessian=None,
              beta0=None, spacing=None, drive=None) -> Trajectory:
    from .harness.loader import check_run_args  # validation only; no C is called

    t_end, dt, record_every = check_run_args(t_end, dt, record_every, integrator)
    dyn = {1: 1, 2: 2, "single": 1, "double": 2}.get(dynamics)
    if dyn is None:
        raise ValueError(f"dynamics must be 'single'/'double' (or 1/2), got {dynamics!r}")
    if collision_tol is None:
        if d is None:
            raise ValueError("give collision_tol or the desired distance d (tol = 1e-9 d)")
        collision_tol = 1e-9 * float(d)
    tol = float(collision_tol)
    if not (math.isfinite(R) and R > 0):
        raise ValueError(f"R must be a finite number > 0, got {R!r}")
    x = np.array(x0, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"x0 must have shape (N, m), got {np.shape(x0)}")
    N, m = x.shape
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 is not finite for agent {int(np.nonzero(~np.isfinite(x).all(1))[0][0]) + 1}")
    if dyn == 2:
        v = np.zeros((N, m)) if v0 is None else np.array(v0, dtype=float)
        if v.shape != (N, m):
            raise ValueError(f"v0 must have shape ({N}, {m}), got {np.shape(v0)}")
        if not np.all(np.isfinite(v)):
            raise ValueError("v0 is not finite")
    else:
        if v0 is not None:
            raise ValueError("v0 must be None for the single integrator (no velocity state)")
        v = np.zeros((N, m))
    zero = np.zeros(m)
    if law is not None and law.is_default:
        law = None
    if law is not None:
        if integrator != "euler":
            raise ValueError(f"integrator={integrator!r}: law {law.label} runs with 'euler' only")
        if law.weighted and hessian is None:
            raise ValueError("law weighted needs hessian(i, t, x_i)")
    ext = law is not None and law.placement == "extension"
    pw = law is not None and law.placement == "pairwise"
    zlaw = (reference_law.state_init(law, N, m, beta if beta0 is None else float(beta0))
            if law is not None else None)

    # ---- per-pair potentials: pg(i, j, rel, initial), 0-based i, j ----------------
    if spacing is None:
        def pg(i, j, rel, ini):
            return potential_grad(rel, ini)

        def pot(i, j, rel, ini):
            return potential(rel, ini)
    else:
        spacing = np.asarray(spacing, dtype=float)
        if spacing.shape != (N, N):
            raise ValueError(f"spacing: must be the {N} x {N} table of d_ij, got shape "
                             f"{spacing.shape}")

        def pg(i, j, rel, ini):
            return potential_grad(rel, ini, float(spacing[i, j]))

        def pot(i, j, rel, ini):
            return potential(rel, ini, float(spacing[i, j]))

    # ---- initial graph -----------------------------------------------------------
    eye = np.eye(N, dtype=bool)
    _, r = _distances(x)
    init = (r < R) & ~eye
    iu = np.nonzero(np.triu(init, 1))
    if iu[0].size:
        k = int(np.argmin(r[iu]))
        if r[iu][k] <= tol:
            raise coincident_error(int(iu[0][k]) + 1, int(iu[1][k]) + 1, float(r[iu][k]), tol)
    comps = components(init)
    if len(comps) > 1:
        other = min(c[0] for c in comps if 1 not in c)
        raise disconnected_error(1, other, len(comps), R, comps if N <= 100 else None)
    n_init = int(iu[0].size)

    nsteps = num_steps(t_end, dt)
    npairs = N * (N - 1) / 2.0
    recs: dict[str, list] = {k: [] for k in ("t", "x", "v", "min_distance", "edges_lost", "W",
                                              "W1", "max_phi_l1", "pi_phi_norm",
                                              "sign_switches", "edges", "z")}
    prev_sign = None      # single: (N, m); double: (N, N, m) with prev_near
    prev_near = None
    prev_sigma = np.zeros((N, N, m))  # coupled solve warm start (antisymmetric)
    sw = 0
    status, agents, fail_value, what = STATUS_OK, (), 0.0, 0
    start = time.perf_counter()

    def record(t, u, near, r, ph, have_nb):
        recs["t"].append(t)
        recs["x"].append(x.copy())
        recs["v"].append(v.copy() if dyn == 2 else (u.copy() if u is not None
                                                     else np.full((N, m), np.nan)))
        pairs = np.nonzero(np.triu(near, 1)) if have_nb else (np.array([], int),) * 2
        ne = int(pairs[0].size)
        recs["min_distance"].append(float(np.min(r[pairs])) if ne else
                                    (math.inf if have_nb else math.nan))
        recs["edges_lost"].append(int(np.sum(np.triu(init & ~near, 1))) if have_nb else -1)
        recs["edges"].append(ne if have_nb else -1)
        recs["sign_switches"].append(sw)
        if zlaw is not None:
            recs["z"].append(zlaw.copy())
        W = 0.0
        if potential is not None:
            try:
                if have_nb:
                    for i, j in zip(*pairs):
                        W += float(pot(i, j, x[i] - x[j], bool(init[i, j])))
                    if npairs > ne and spacing is None:
                        W += (npairs - ne) * float(potential(np.eye(m)[0] * R, False))
                    elif npairs > ne:   # each far pair's own constant V(R) (its d_ij)
                        for i, j in zip(*np.nonzero(np.triu(~near & ~eye, 1))):
                            W += float(pot(i, j, np.eye(m)[0] * R, False))
                    if dyn == 2:
                        W += 0.5 * float(np.sum((v - v.mean(axis=0)) ** 2))
                else:
                    W = math.nan
            except (ArithmeticError, ValueError):   # e.g. V at r = 0 in a failure record
                W = math.nan
        recs["W"].append(W)
        W1 = 0.0
        x_ok = bool(np.all(np.isfinite(x)))
        if grad is not None and (dyn == 1 or S is not None):
            if x_ok:
                G = sum(np.asarray(grad(i + 1, t, x[i]), float) for i in range(N))
                W1 = 0.5 * float(G @ G)
                if dyn == 2:
                    # corrected S_i = -S(i, ...) (printed): sum v - sum S_corr
                    Q = v.sum(axis=0) + sum(np.asarray(S(i + 1, t, x[i], v[i]), float)
                                            for i in range(N))
                    W1 += 0.5 * float(Q @ Q)
            else:
                W1 = math.nan
        recs["W1"].append(W1)
        if ph is None and x_ok:
            ph = np.array([phi(i + 1, t, x[i], v[i] if dyn == 2 else zero) for i in range(N)],
                          dtype=float)
        if ph is None:
            recs["max_phi_l1"].append(math.nan)
            recs["pi_phi_norm"].append(math.nan)
        else:
            recs["max_phi_l1"].append(float(np.max(np.sum(np.abs(ph), axis=1))))
            recs["pi_phi_norm"].append(float(np.linalg.norm(ph - ph.mean(axis=0))))

    k = 0
    t = 0.0
    u = None
    near = np.zeros((N, N), dtype=bool)
    r = np.zeros((N, N))
    have_nb = False
    while True:
        t = t_end if k == nsteps else k * dt
        tn = t_end if k + 1 >= nsteps else (k + 1) * dt
        h = dt if k == nsteps else tn - t
        u, have_nb, ph = None, False, None
        bad_x = ~np.isfinite(x).all(axis=1)
        bad_v = ~np.isfinite(v).all(axis=1) if dyn == 2 else np.zeros(N, bool)
        if bad_x.any() or bad_v.any():
            status, what = STATUS_NONFINITE, 0 if bad_x.any() else 1
            agents = (int(np.nonzero(bad_x if bad_x.any() else bad_v)[0][0]) + 1,)
            break
        rel, r = _distances(x)
        near = (r < R) & ~eye
        have_nb = True
        pairs = np.nonzero(np.triu(near, 1))
        if pairs[0].size:
            kk = int(np.argmin(r[pairs]))
            if r[pairs][kk] <= tol:
                status, fail_value = STATUS_COLLISION, float(r[pairs][kk])
                agents = (int(pairs[0][kk]) + 1, int(pairs[1][kk]) + 1)
                break
        lost = np.nonzero(np.triu(init & ~near, 1))
        if lost[0].size:
            status = STATUS_EDGE_LOST
            a, b = int(lost[0][0]), int(lost[1][0])
            agents, fail_value = (a + 1, b + 1), float(r[a, b])
            break

        # ---- controls ------------------------------------------------------------
        if law is not None:
            u, dzlaw, ph, s_all, sabs_all, g_all = reference_law.controls(
                law, dyn, t, x, v, zlaw, near, init, phi, pg, hessian, alpha, beta, drive)
            if ext:
                ph = None     # records: phi(i, t, x_i, 0), as sim.c
        else:
            u = np.zeros((N, m))
            ph = np.zeros((N, m))
            s_all = np.zeros((N, m))
            sabs_all = np.zeros((N, m))
            for i in range(N):
                nb = np.nonzero(near[i])[0]
                vi = v[i] if dyn == 2 else zero
                ph[i] = phi(i + 1, t, x[i], vi)
                s = np.zeros(m)
                sv = np.zeros(m)
                ss = np.zeros(m)
                kappa = 0.0
                sabs = np.zeros(m)
                for j in nb:
                    rx = x[i] - x[j]
                    g = np.asarray(pg(i, j, rx, bool(init[i, j])), dtype=float)
                    s = s + g
                    sabs = sabs + np.abs(g)
                    if dyn == 2:
                        rv = v[i] - v[j]
                        sv = sv + rv
                        if integrator == "euler":
                            ss = ss + np.sign(rv)
                        elif integrator == "implicit-sgn":
                            ss = ss + np.clip(rv / (2.0 * beta * h), -1.0, 1.0)
                    elif integrator != "euler":
                        kappa += _kappa_term(lambda q, ini: pg(i, j, q, ini), rx,
                                             bool(init[i, j]), R)
                s_all[i] = s
                sabs_all[i] = sabs
                if dyn == 1:
                    if integrator == "euler":
                        sig = np.sign(s)
                    else:
                        den = beta * h * kappa
                        sig = np.clip(s / den, -1.0, 1.0) if (den > 0 and math.isfinite(den)) \
                            else np.sign(s)
                    u[i] = -alpha * s - beta * sig + ph[i]
                else:
                    u[i] = -s - alpha * sv - beta * ss + ph[i]
            if dyn == 2 and integrator == "implicit-sgn-coupled":
                ei, ej = pairs
                z = v + h * u
                sigma0 = np.where(near[..., None], prev_sigma, 0.0)[ei, ej]
                fresh = ~(prev_near[ei, ej] if prev_near is not None else np.zeros(ei.size, bool))
                sigma0[fresh] = np.clip((z[ei[fresh]] - z[ej[fresh]]) / (2.0 * beta * h), -1, 1)
                vplus, sig = _dual_prox(z, ei, ej, beta * h, sigma0)
                u = (vplus - v) / h if h > 0 else u
                prev_sigma = np.zeros((N, N, m))
                prev_sigma[ei, ej] = sig
                prev_sigma[ej, ei] = -sig
        if not np.all(np.isfinite(u)):
            status, what = STATUS_NONFINITE, 2
            agents = (int(np.nonzero(~np.isfinite(u).all(axis=1))[0][0]) + 1,)
            break

        # ---- sign switches of the sgn arguments ---------------------------------
        # (values inside the round-off floor count as sign 0, as in sim.c)
        if pw:
            # pairwise: the law's own arguments g_ij = dV_ij/dx_i, each pair i < j once
            gabs = np.sum(np.abs(g_all), axis=2, keepdims=True)
            sign_now = np.where(np.abs(g_all) > _SWITCH_FLOOR * gabs, np.sign(g_all), 0.0)
            if prev_sign is not None:
                both = np.triu(near & prev_near, 1)[..., None]
                sw += int(np.sum(both & (sign_now * prev_sign < 0)))
        elif dyn == 1 and not ext:
            sign_now = np.where(np.abs(s_all) > _SWITCH_FLOOR * sabs_all, np.sign(s_all), 0.0)
            if prev_sign is not None:
                sw += int(np.sum(sign_now * prev_sign < 0))
        else:
            vs = zlaw[:, :m] if ext else v
            yv = vs[:, None, :] - vs[None, :, :]
            floor = _SWITCH_FLOOR * (np.abs(vs)[:, None, :] + np.abs(vs)[None, :, :] + h * beta)
            sign_now = np.where(np.abs(yv) > floor, np.sign(yv), 0.0)
            if prev_sign is not None:
                both = np.triu(near & prev_near, 1)[..., None]
                sw += int(np.sum(both & (sign_now * prev_sign < 0)))
        prev_sign, prev_near = sign_now, near

        if k % record_every == 0 or k == nsteps:
            record(t, u, near, r, ph, True)
            sw = 0
        if k == nsteps:
            break
        if zlaw is not None:
            zlaw = zlaw + h * dzlaw
        if dyn == 1:
            x = x + h * u
        else:
            v = v + h * u
            x = x + h * v
        k += 1

    if status != STATUS_OK:
        # as in sim.c: no u (single: v = NaN), phi re-evaluated if x is finite
        record(t, None, near if have_nb else np.zeros((N, N), bool), r, None, have_nb)
    wall = time.perf_counter() - start
    zrec = recs.pop("z")
    arrays = {key: np.array(val) for key, val in recs.items()}
    arrays["x"] = arrays["x"].reshape(-1, N, m)
    arrays["v"] = arrays["v"].reshape(-1, N, m)
    ftime = None if status == STATUS_OK else float(t)
    msg = failure_message(status, float(t), agents, fail_value, R=R, tol=tol, what=what,
                          steps=k)
    return Trajectory(**arrays, status=status, failure_time=ftime, failure_agents=agents,
                      message=msg, steps=k, wall_seconds=wall, dynamics=dyn,
                      integrator=integrator, dt=dt, R=float(R), source="reference",
                      extra={"n_initial_edges": n_init, "collision_tol": tol,
                             **({} if zlaw is None else
                                {"law_state": np.array(zrec).reshape(len(zrec), N, zlaw.shape[1])})})
