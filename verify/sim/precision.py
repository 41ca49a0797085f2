"""φ_i of the single-precision controller (``--scalar float``) against the double one,
at the states of a simulated double run.

The float C is evaluated where the double closed loop went (the records of a
:class:`~verify.sim.trajectory.Trajectory`), so the comparison measures the
controller's arithmetic alone, not the divergence of two closed loops (the float
loop's own metrics are a separate run, :func:`verify.sim.pipeline.run_spec` with
``scalar="float"``).  Both controllers are :class:`codegen.compiled.CompiledController`
objects of the same backend; the float one takes its inputs rounded to the nearest
float, as an agent with a float controller reading double sensors.

The error of one point (record q, agent i) is normwise and relative to
``|φ| + scale``::

    e_qi = ||φ_f - φ_d||_inf / (||φ_d||_inf + s),   s = FLOOR_RATIO * max_qi ||φ_d||_inf

Why ``+ s``: rounding t, x to float perturbs them by u = 2^-24 ≈ 6e-8 relative, and
every float operation adds an error of u relative to its operands, not to the result;
φ_i (Eq. usingleswarm: -H_i^{-1}(τ ∇f_i + ∂_t ∇f_i), Eq. uswarm) is a sum of terms of
the run's scale that cancel where φ_i crosses 0, so there the error is u times the
terms' size and a pure relative error is unbounded.  ``s`` makes the measure
relative where |φ| is not tiny (|φ| ≫ s) and absolute, in units of the run's largest
φ, where it is.  With κ the condition number of φ_i in (t, x) and k the operation
count of the longest dependency chain, e ≲ (κ + k) u; :data:`TOLERANCE` = 1e-4
allows κ + k ≈ 1700.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: s / max ||φ_d||_inf (module docstring)
FLOOR_RATIO = 1e-3
#: documented tolerance of ``max_rel`` (docs/how-to/single-precision.md)
TOLERANCE = 1e-4
#: unit roundoff of float (2^-24)
FLOAT_U = 2.0 ** -24


@dataclass(frozen=True)
class PhiPrecision:
    """The float-vs-double φ_i comparison over one run (module docstring)."""

    max_rel: float          # max_qi e_qi
    max_abs: float          # max_qi ||φ_f - φ_d||_inf
    scale: float            # max_qi ||φ_d||_inf
    floor: float            # s = FLOOR_RATIO * scale
    worst_t: float          # t and agent (1-based) of the largest e_qi
    worst_agent: int
    points: int             # records x agents compared
    backend: str

    @property
    def ok(self) -> bool:
        """``max_rel <= TOLERANCE`` (and finite)."""
        return bool(np.isfinite(self.max_rel) and self.max_rel <= TOLERANCE)

    def line(self) -> str:
        """The one-line summary ``tvswarm simulate --scalar float`` prints."""
        return (f"phi float vs double: max rel error {self.max_rel:.3g} "
                f"(||dphi||_inf / (||phi||_inf + {self.floor:.3g}), at t = {self.worst_t:.6g}, "
                f"agent {self.worst_agent}; max abs error {self.max_abs:.3g}, "
                f"max |phi| {self.scale:.3g}; {self.points} points of the double run, "
                f"{self.backend} kernels; tolerance {TOLERANCE:g}: "
                f"{'within' if self.ok else 'EXCEEDED'})")

    def to_dict(self) -> dict:
        return {"max_rel": self.max_rel, "max_abs": self.max_abs, "phi_scale": self.scale,
                "floor": self.floor, "floor_ratio": FLOOR_RATIO, "worst_t": self.worst_t,
                "worst_agent": self.worst_agent, "points": self.points,
                "backend": self.backend, "tolerance": TOLERANCE, "within": self.ok}


def phi_pairs(der, traj, backend: str = "sympy", *, build_dir=None):
    """(φ_d, φ_f), each of shape (records, N, m): the double and the float
    controller's φ_i at every record of ``traj`` (a double run)."""
    from codegen.compiled import CompiledController
    dbl = CompiledController(der, backend, build_dir=build_dir)
    flt = CompiledController(der, backend, build_dir=build_dir, scalar="float")
    p = der.problem
    use_v = p.kernel_dynamics == "double"
    if use_v and p.dynamics != "double":
        raise ValueError("phi_pairs: the law's internal velocity z_i is not recorded; "
                         "compare a spec with the paper's law or a double integrator")
    t = np.asarray(traj.t, dtype=float)
    out_d = np.empty((t.shape[0], p.N, p.m))
    out_f = np.empty_like(out_d)
    for i in range(1, p.N + 1):
        x = traj.x[:, i - 1, :]
        v = traj.v[:, i - 1, :] if use_v else None
        out_d[:, i - 1] = dbl.phi(i, t, x, v)
        out_f[:, i - 1] = flt.phi(i, t, x, v)
    return out_d, out_f


def phi_precision(der, traj, backend: str = "sympy", *, build_dir=None) -> PhiPrecision:
    """The float-vs-double comparison of φ_i at the records of the double run
    ``traj`` (module docstring)."""
    phi_d, phi_f = phi_pairs(der, traj, backend, build_dir=build_dir)
    norm_d = np.max(np.abs(phi_d), axis=-1)                  # (records, N)
    diff = np.max(np.abs(phi_f - phi_d), axis=-1)
    if not (np.all(np.isfinite(norm_d)) and np.all(np.isfinite(diff))):
        bad = np.argwhere(~(np.isfinite(norm_d) & np.isfinite(diff)))[0]
        raise ValueError(f"phi is not finite at t = {traj.t[bad[0]]:g}, agent {bad[1] + 1} "
                         f"(double or float); no precision figure")
    scale = float(np.max(norm_d))
    floor = FLOOR_RATIO * scale
    rel = diff / (norm_d + floor) if scale > 0 else diff
    q, i = np.unravel_index(int(np.argmax(rel)), rel.shape)
    return PhiPrecision(float(rel[q, i]), float(np.max(diff)), scale, floor,
                        float(traj.t[q]), int(i) + 1, int(rel.size), backend)
