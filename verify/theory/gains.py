"""The gain conditions on β, sampled and certified.

* single integrator, Theorem theoremswarm: β ≥ ‖φ_i‖₁ for all i and t.  The proof's
  inequality uses s_iᵀφ_i ≤ ‖s_i‖₁‖φ_i‖_∞, so β ≥ ‖φ_i‖_∞ is what it actually needs
  (weaker, reported beside it).
* double integrator, Theorem theoremswarmdouble: β ≥ ‖(Π⊗I_m)Φ‖₂ / √λ₂(L).

Certified bounds use interval arithmetic with branch and bound
(:mod:`symbolic.intervals`, python-flint arb) over the horizon t ∈ [0, t_end] and a
state region.  Default region (Remark after Theorem theoremswarm): ‖x_i − x*(t)‖ < NR,
over-approximated by the box x*(t) + [−NR, NR]^m (the box contains the ball, so the
bound stays valid); for the double integrator also v_i ∈ v*(t) + [−ω, ω]^m with ω
given by ``v_radius`` (default R; the paper gives no velocity region).  A ``box``
region |x_k| ≤ H (and |v_k| ≤ ω) is used when x*(t) has no closed form or on request.

λ₂: a certified lower bound for the initial graph, and the worst case over connected
graphs on N nodes, the path graph, λ₂ = 2(1 − cos(π/N)).
"""

from __future__ import annotations

from symbolic.derive import substitute_parameters as _substitute_parameters

import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from symbolic import guard
from symbolic.assumptions import AssumptionReport
from symbolic.convexity import rewrite_hyperbolic
from symbolic.derive import Derivation
from symbolic.geometry import adjacency
from symbolic.reporting import TextAsMarkdown
from symbolic.intervals import Box, certify_lambda2_lower, maximize, path_graph_lambda2
from verify.theory.proofs.bounded import keep

TOL = 1e-3            # relative tolerance asked of branch and bound
MAX_BOXES = 6000


@dataclass(frozen=True)
class Region:
    kind: str                 # "ball" (around x*) | "box" (around 0)
    radius: float             # half-width for x
    v_radius: float           # half-width for v (double)
    origin: str = ""          # "" (named by the user or the default) | why it was chosen

    def describe(self, N: int, R: float) -> str:
        """The region in words, with the radius actually used."""
        if self.origin:
            centre = "|x_i - x*(t)|_inf" if self.kind == "ball" else "|x_k|"
            return f"{centre} <= {self.radius:.6g} ({self.origin})"
        if self.kind == "ball" and self.radius == N * R:
            return (f"|x_i - x*(t)|_inf <= {self.radius:g} (box around the ball of radius "
                    f"N R = {N * R:g} of the Remark after Theorem theoremswarm)")
        if self.kind == "ball":
            return (f"|x_i - x*(t)|_inf <= {self.radius:g} (box around the ball of radius "
                    f"{self.radius:g} around x*(t))")
        return f"|x_k| <= {self.radius:g}"


def default_region(der: Derivation, kind: str = "ball", radius: float | None = None,
                   v_radius: float | None = None) -> Region:
    p = der.problem
    if kind not in ("ball", "box"):
        raise ValueError(f"region: must be 'ball' or 'box', got {kind!r}")
    if radius is None:
        radius = p.N * p.swarm.R if kind == "ball" else p.checks.x_box
    if v_radius is None:
        v_radius = p.swarm.R
    for name, val in (("region radius", radius), ("v_radius", v_radius)):
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"{name}: must be a finite number > 0, got {val}")
    return Region(kind, float(radius), float(v_radius))


#: ``--region run``: the run's envelope is widened by this factor (a margin for runs
#: from nearby initial states; the region is still only sampled to contain the runs)
RUN_FACTOR = 1.25
#: a certified β more than this many times the sampled one is explained (region or bound)
#: and, when a run is at hand, certified again over the run's envelope
GAP_RATIO = 10.0


@dataclass(frozen=True)
class RunRegion:
    """``--region run[:FACTOR]``: the region is the simulated run's envelope × ``scale``
    (FACTOR), known only once the run is done (:func:`envelope_region`)."""

    scale: float = RUN_FACTOR


@dataclass(frozen=True)
class Envelope:
    """How far one simulated run strayed from the region's centre: the largest
    |x_i(t) − c(t)|_∞ and |v_i(t) − ċ(t)|_∞ over its recorded samples, c = x*(t) (kind
    "ball", where x*(t) has a closed form) or 0 (kind "box")."""

    kind: str
    radius: float
    v_radius: float
    samples: int


def run_envelope(der: Derivation, assumptions, t, x, v) -> Envelope | None:
    """The :class:`Envelope` of a run recorded at times ``t`` (shape (T,)) with positions
    ``x`` and velocities ``v`` (shape (T, N, m)); None for a run without finite samples.
    The centre is the one the region would use (:func:`_centre`)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    v = np.zeros_like(x) if v is None or np.size(v) != np.size(x) else np.asarray(v, float)
    ok = np.isfinite(t) & np.isfinite(x).all(axis=(1, 2)) & np.isfinite(v).all(axis=(1, 2))
    if not ok.any():
        return None
    t, x, v = t[ok], x[ok], v[ok]
    xs, vs, _ = _centre(der, assumptions, Region("ball", 1.0, 1.0))
    kind = "ball"
    if xs is None:
        kind, xs, vs = "box", sp.zeros(x.shape[2], 1), sp.zeros(x.shape[2], 1)
    tt = der.symbols.t
    c = np.stack([np.broadcast_to(sp.lambdify(tt, e, "numpy")(t), t.shape) for e in xs], -1)
    cv = np.stack([np.broadcast_to(sp.lambdify(tt, e, "numpy")(t), t.shape) for e in vs], -1)
    rx = float(np.max(np.abs(x - c[:, None, :])))
    rv = float(np.max(np.abs(v - cv[:, None, :])))
    return Envelope(kind, rx, rv, int(t.size))


def envelope_region(env: Envelope, factor: float = RUN_FACTOR) -> Region:
    """The region ``factor`` × the run's envelope (a floor keeps it a box of positive
    width for a run that sat at its centre).  Its description says what it is: a region
    the run was *sampled* to stay in, which no theorem makes invariant."""
    rx = max(factor * env.radius, 1e-6)
    rv = max(factor * env.v_radius, 1e-6)
    origin = (f"{factor:g} x the simulated run's envelope, {env.radius:.6g} over its "
              f"{env.samples} samples: the run stays inside, no theorem makes it invariant")
    return Region(env.kind, rx, rv, origin)


@dataclass(frozen=True)
class Bound:
    """A certified upper bound and the value attained at a concrete point."""

    upper: float
    attained: float
    agent: int | None
    t: float | None
    converged: bool
    point: dict | None = None     # double: the state where ``attained`` was evaluated

    @property
    def gap(self) -> float:
        return self.upper - self.attained


@dataclass(frozen=True)
class GainReport(TextAsMarkdown):
    dynamics: str
    beta: float
    condition: str
    region: str
    certified: Bound | None            # required β, certified over the region
    weaker: Bound | None               # single: ‖φ_i‖_∞ (what the proof needs)
    sampled: float | None              # required β along a simulated trajectory
    sampled_weaker: float | None
    lambda2_initial: float | None      # certified lower bound, initial graph
    lambda2_path: float | None         # worst connected graph on N nodes
    certified_path: float | None       # double: bound with the path-graph λ₂
    notes: tuple[str, ...] = field(default_factory=tuple)
    run_region: str | None = None      # the run's envelope × RUN_FACTOR (see _gap_note)
    run_certified: Bound | None = None  # required β certified over run_region

    @property
    def margin(self) -> float | None:
        return None if self.certified is None else self.beta - self.certified.upper

    @property
    def verdict(self) -> str:
        if self.certified is not None and math.isfinite(self.certified.upper) \
                and self.beta >= self.certified.upper:
            return "meets the certified condition"
        if self.sampled is not None and self.beta < self.sampled:
            return "VIOLATED along the simulated trajectory"
        if self.sampled is not None and self.run_certified is not None \
                and math.isfinite(self.run_certified.upper) \
                and self.beta >= self.run_certified.upper:
            return ("holds along the simulated trajectory and meets the bound certified over "
                    "the run's envelope, but not certified over the region")
        if self.sampled is not None:
            return "holds along the simulated trajectory but not certified over the region"
        return "not certified over the region"

    def to_dict(self) -> dict:
        def b(x):
            return None if x is None else {"upper": _num(x.upper), "attained": _num(x.attained),
                                           "agent": x.agent, "t": x.t, "converged": x.converged,
                                           "gap": _num(x.gap), "point": x.point}
        return {"dynamics": self.dynamics, "condition": self.condition, "region": self.region,
                "beta": self.beta, "required_certified": b(self.certified),
                "weaker_condition_certified": b(self.weaker),
                "required_sampled": _num(self.sampled), "weaker_sampled": _num(self.sampled_weaker),
                "lambda2_initial_lower": _num(self.lambda2_initial),
                "lambda2_path_graph": _num(self.lambda2_path),
                "required_certified_path_graph": _num(self.certified_path),
                "margin": _num(self.margin), "verdict": self.verdict, "notes": list(self.notes),
                "run_region": self.run_region, "required_certified_run_envelope": b(self.run_certified)}

    def to_text(self) -> str:
        lines = [f"gain condition ({self.dynamics} integrator): {self.condition}",
                 f"  region: {self.region}",
                 f"  spec's beta = {self.beta:g}"]
        if self.sampled is not None:
            lines.append(f"  required beta, sampled along the simulated run: {self.sampled:.6g}"
                         + (f"  (weaker condition |phi_i|_inf: {self.sampled_weaker:.6g})"
                            if self.sampled_weaker is not None else ""))
        if self.certified is not None:
            c = self.certified
            lines.append(f"  required beta, certified: <= {c.upper:.6g} (attained {c.attained:.6g}"
                         f" at agent {c.agent}, t = {_fmt_t(c.t)}; gap {c.gap:.3g}"
                         f"{'' if c.converged else ', box budget exhausted'})")
            if c.point is not None:
                fmt = lambda rows: "; ".join("(" + ", ".join(f"{v:.6g}" for v in r) + ")"
                                             for r in rows)
                lines.append(f"    witness point: t = {c.point['t']:.10g}, x = {fmt(c.point['x'])}")
                lines.append(f"                   v = {fmt(c.point['v'])}")
        if self.run_certified is not None:
            c = self.run_certified
            lines.append(f"  required beta, certified over the run's envelope: <= {c.upper:.6g} "
                         f"(attained {c.attained:.6g}{'' if c.converged else ', box budget exhausted'})")
            lines.append(f"    envelope region: {self.run_region}")
        if self.weaker is not None:
            w = self.weaker
            lines.append(f"  weaker condition the proof needs (|phi_i|_inf), certified: <= "
                         f"{w.upper:.6g} (attained {w.attained:.6g})")
        if self.lambda2_initial is not None:
            lines.append(f"  lambda2 of the initial graph >= {self.lambda2_initial:.6g} (certified); "
                         f"path graph (worst connected graph on N nodes) = {self.lambda2_path:.6g}")
        if self.certified_path is not None:
            lines.append(f"  required beta with the path-graph lambda2: <= {self.certified_path:.6g}")
        if self.margin is not None:
            lines.append(f"  margin beta - certified = {self.margin:.6g}")
        lines.append(f"  verdict: beta {self.verdict}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else None)


def _fmt_t(t):
    return "?" if t is None else f"{t:.4g}"


def _centre(der: Derivation, assumptions: AssumptionReport | None, region: Region):
    """x*(t), v*(t) as SymPy vectors for the region's centre (zeros for a box region)."""
    m, N = len(der.symbols.x), len(der.agents)
    zero = sp.Matrix.zeros(m, 1)
    if region.kind == "box":
        return zero, zero, None
    if assumptions is not None and getattr(assumptions, "skipped", False):
        return None, None, ("assumption checks skipped (--no-checks), so no closed-form x*(t): "
                            "used the box region instead")
    if assumptions is None or assumptions.sigma is None or assumptions.g is None:
        return None, None, ("x*(t) has no closed form (costs outside the theorems' class): "
                            "used the box region instead")
    G = sp.Matrix.zeros(m, 1)
    for g in assumptions.g:
        G += g
    xs = -G / (N * assumptions.sigma)
    return xs, xs.diff(der.symbols.t), None


def _phi_explicit(a, dynamics):
    """φ_i written out, with sinh u = tanh u · cosh u (an identity) so that tanh-like
    quotients such as sinh²/cosh² get tight interval enclosures."""
    prog = a.phi(dynamics)
    ex = prog.explicit(max_ops=200000)
    if ex is None:
        raise ValueError(f"agent {a.i}: phi too large to bound (program of {len(prog.steps)} steps)")
    return ex.applyfunc(rewrite_hyperbolic)


def certify_single(der: Derivation, assumptions, region: Region, tol=TOL, max_boxes=MAX_BOXES,
                   progress=None):
    """Certified max over agents, horizon and region of ‖φ_i‖₁ and ‖φ_i‖_∞.
    ``progress(done, total)`` is called after each agent (total = N).  Past the
    command's budget (:func:`symbolic.guard.budget`) it raises
    :class:`symbolic.guard.Undecided` (:func:`verify.theory.check_report.run_check` runs
    it guarded: "not established (budget)")."""
    sy, T = der.symbols, der.problem.simulation.t_end
    xs, _, note = _centre(der, assumptions, region)
    notes = [note] if note else []
    if xs is None:
        region = Region("box", der.problem.checks.x_box, region.v_radius)
        xs, _, _ = _centre(der, assumptions, region)
    ys = sp.symbols(f"y0:{len(sy.x)}", real=True)
    sub = {x: xs[k] + ys[k] for k, x in enumerate(sy.x)}
    box = Box((*ys, sy.t), (*[(-region.radius, region.radius)] * len(ys), (0.0, T)))
    best = {"sum_abs": None, "max_abs": None}
    seen = {}
    tick = progress or (lambda done, total: None)
    for done, a in enumerate(der.agents, 1):
        guard.checkpoint("gain certificate")     # the command's budget (symbolic.guard)
        phi = _phi_explicit(a, "single").xreplace(sub)
        key = phi
        if key in seen:
            tick(done, len(der.agents))
            continue
        for comb in best:
            r = maximize(list(phi), box, tol=tol, max_boxes=max_boxes, combine=comb)
            t_at = r.argmax.get(sy.t)
            cand = Bound(r.upper, r.lower, a.i, None if t_at is None else float(t_at), r.converged)
            if best[comb] is None or cand.upper > best[comb].upper:
                best[comb] = cand
        seen[key] = True
        tick(done, len(der.agents))
    return best["sum_abs"], best["max_abs"], region, notes


def _component(c: sp.Expr, state) -> sp.Expr:
    """A component of (Π⊗I)Φ for the interval evaluator: expanded when it is a polynomial
    in the state offsets (quadratic costs: φ_i − mean is affine in y, w, and the expansion
    cancels the agents' shared terms, so the enclosure is tight), else kept as built — the
    expansion of a rational φ_i (H_i⁻¹ of a non-quadratic cost) multiplies out its
    numerators into thousands of terms (9927 operations per component for a quartic cost,
    against a few hundred unexpanded) whose interval enclosure is slower and looser.
    An expansion that overruns its guard (:mod:`symbolic.guard`) keeps the component as
    built (the same function: the bound stays valid)."""
    return guard.expand(c, fallback=keep(c)) if c.is_polynomial(*state) else c


def double_components(der: Derivation, assumptions, region: Region):
    """The components c_ik of (Pi x I)Phi over the region: (components [(i, k, c)],
    the symbols (all y, all w, t), their bounds, x*(t), v*(t), region, notes)."""
    sy, T = der.symbols, der.problem.simulation.t_end
    N, m = len(der.agents), len(sy.x)
    xs, vs, note = _centre(der, assumptions, region)
    notes = [note] if note else []
    if xs is None:
        region = Region("box", der.problem.checks.x_box, region.v_radius)
        xs, vs, _ = _centre(der, assumptions, region)
    Y = [sp.symbols(f"y{i}_0:{m}", real=True) for i in range(N)]
    Wv = [sp.symbols(f"w{i}_0:{m}", real=True) for i in range(N)]
    phis = []
    for i, a in enumerate(der.agents):
        sub = {x: xs[k] + Y[i][k] for k, x in enumerate(sy.x)}
        sub.update({v: vs[k] + Wv[i][k] for k, v in enumerate(sy.v)})
        phis.append(_phi_explicit(a, "double").xreplace(sub))
    mean = sum(phis, sp.Matrix.zeros(m, 1)) / N
    syms = [*(s for y in Y for s in y), *(s for w in Wv for s in w), sy.t]
    comps = [(i, k, _component(phis[i][k] - mean[k], syms[:-1]))
             for i in range(N) for k in range(m)]
    bounds = [*[(-region.radius, region.radius)] * (N * m),
              *[(-region.v_radius, region.v_radius)] * (N * m), (0.0, T)]
    return comps, syms, bounds, xs, vs, region, notes


def certify_double(der: Derivation, assumptions, region: Region, tol=TOL, max_boxes=MAX_BOXES,
                   progress=None, witness=True):
    """Certified bound on sup ‖(Π⊗I)Φ‖₂ over horizon and region: each component of
    (Π⊗I)Φ is bounded separately (branch and bound) and the bounds are combined as
    sqrt(Σ sup c²) — valid, possibly loose.  ``attained`` is ‖(Π⊗I)Φ‖₂ evaluated in
    interval arithmetic at a concrete point (a rigorous lower bound on the sup): the
    best of the branch-and-bound midpoints and of a local optimiser
    (:func:`verify.theory.witness.optimise_witness`) started from them and from seeded
    random points; ``point`` reports it.
    ``progress(done, total)`` is called after each component (total = N m); past the
    command's budget it raises :class:`symbolic.guard.Undecided`, as
    :func:`certify_single`."""
    sy = der.symbols
    N, m = len(der.agents), len(sy.x)
    comps, syms, bounds, xs, vs, region, notes = double_components(der, assumptions, region)
    bnd = dict(zip(syms, bounds))
    total_sq, bb_attained = 0.0, 0.0
    worst = (None, -1.0, None)
    converged = True
    starts = []
    for n, (i, k, c) in enumerate(comps):
        guard.checkpoint("gain certificate")     # the command's budget (symbolic.guard)
        csyms = sorted(c.free_symbols - {sy.t}, key=str)
        box = Box((*csyms, sy.t), (*[bnd[s] for s in csyms], bnd[sy.t]))
        r = maximize([c], box, tol=tol, max_boxes=max_boxes, combine="max_abs")
        total_sq += r.upper ** 2
        bb_attained = max(bb_attained, r.lower)   # |c_ik| <= |(Pi x I)Phi|_2 there
        converged &= r.converged
        if r.upper > worst[1]:
            worst = (i + 1, r.upper, r.argmax.get(sy.t))
        starts.append([float(r.argmax.get(s, 0.0)) for s in syms])
        if progress is not None:
            progress(n + 1, N * m)
    upper = math.sqrt(total_sq) * (1 + 1e-12)
    notes.append("components of (Pi x I)Phi bounded separately and combined as "
                 "sqrt(sum sup c^2): a valid but possibly loose bound")
    t_at = None if worst[2] is None else float(worst[2])
    bound = Bound(upper, bb_attained, worst[0], t_at, converged)
    if not witness:
        return bound, region, notes
    from verify.theory.witness import optimise_witness
    w = optimise_witness([c for _, _, c in comps], syms, bounds, starts=starts)
    if w is None:
        notes.append("witness: no CasADi translation of (Pi x I)Phi; the largest single "
                     "component at a branch-and-bound midpoint is reported")
        return bound, region, notes
    notes.append(f"witness: |(Pi x I)Phi|_2 evaluated in interval arithmetic (170 bits) at "
                 f"the reported point, the best of {w.starts} local maximisations (IPOPT "
                 f"via CasADi, from the {len(starts)} branch-and-bound midpoints and "
                 f"{w.starts - len(starts)} seeded random starts); the largest single "
                 f"component at a midpoint was {bb_attained:.6g}")
    if w.value < bb_attained:        # cannot happen (the midpoints are starts); keep it safe
        return bound, region, notes
    point = _state_point(w, comps, syms, xs, vs, N, m)
    agent = max(range(N), key=lambda i: sum(w.components[i * m + k] ** 2 for k in range(m)))
    return Bound(upper, w.value, agent + 1, point["t"], converged, point), region, notes


def _state_point(w, comps, syms, xs, vs, N, m) -> dict:
    """The witness as a state: t, offsets y, w (the evaluated point) and x_i, v_i."""
    t = w.point[str(syms[-1])]
    tt = syms[-1]
    xc = [float(e.subs(tt, t)) for e in xs]
    vc = [float(e.subs(tt, t)) for e in vs]
    y = [[w.point[str(syms[i * m + k])] for k in range(m)] for i in range(N)]
    wv = [[w.point[str(syms[N * m + i * m + k])] for k in range(m)] for i in range(N)]
    return {"t": t, "y": y, "w": wv,
            "x": [[xc[k] + y[i][k] for k in range(m)] for i in range(N)],
            "v": [[vc[k] + wv[i][k] for k in range(m)] for i in range(N)],
            "offsets": {k: v for k, v in w.point.items()}}


def lambda2_bounds(x0: np.ndarray | None, R: float, N: int) -> tuple[float | None, float]:
    """(certified lower bound on λ₂ of the initial graph or None, λ₂ of the path graph
    rounded down)."""
    path = float(path_graph_lambda2(N).lower())
    if x0 is None:
        return None, path
    A = adjacency(x0, R).astype(int)
    return float(certify_lambda2_lower(A)), path


ESTABLISHED = ("holds", "holds if corrected")


def choose_lambda2(lam0: float | None, lam_path: float,
                   connectivity: tuple[str, str, str] | None) -> tuple[float, str]:
    """(λ₂ the certified double bound divides by, the note saying why).

    The barrier potential keeps every initial edge while connectivity maintenance holds,
    and adding edges cannot lower λ₂, so λ₂(L(t)) ≥ λ₂(G(0)) then: the initial graph's
    certified lower bound is used when the claim graph establishes connectivity
    maintenance (status "holds" or "holds if corrected"); otherwise the path graph
    (the worst connected graph on N nodes)."""
    if lam0 is None or not lam0 > 0:
        return lam_path, (f"certified bound divides by the path-graph lambda2 ({lam_path:.6g}): "
                          + ("no initial positions (no simulated run), so no lambda2(G(0))"
                             if lam0 is None else "the initial graph is not connected"))
    if connectivity is None:
        return lam_path, (f"certified bound divides by the path-graph lambda2 ({lam_path:.6g}): "
                          f"connectivity maintenance was not assessed, so lambda2(G(0)) = "
                          f"{lam0:.6g} is not used")
    cid, level, reason = connectivity
    if level in ESTABLISHED:
        return lam0, (f"certified bound divides by sqrt of the initial graph's lambda2 "
                      f"({lam0:.6g}, certified lower bound): lambda2(L(t)) >= lambda2(G(0)) "
                      f"while every initial edge is kept, which connectivity maintenance "
                      f"({cid}: {level}) gives; path-graph value {lam_path:.6g} shown beside it")
    return lam_path, (f"certified bound divides by the path-graph lambda2 ({lam_path:.6g}), "
                      f"not lambda2(G(0)) = {lam0:.6g}: connectivity maintenance ({cid}) is "
                      f"{level} ({reason[:160]})")


def gain_report(der: Derivation, assumptions: AssumptionReport | None, *,
                region: Region | None = None, envelope: Envelope | None = None,
                metrics: dict | None = None,
                x0: np.ndarray | None = None, certify: bool = True,
                progress=None, connectivity: tuple[str, str, str] | None = None) -> GainReport:
    """The gain report; ``progress(done, total)`` follows the interval certificate.
    ``connectivity`` = (claim id, status, reason) of connectivity maintenance from the
    claim graph (see :func:`choose_lambda2`).  ``envelope``: the simulated run's
    (:func:`run_envelope`); when the certified β is more than :data:`GAP_RATIO` × the
    sampled one, the report says why (:func:`_gap_note`) and certifies β again over
    :func:`envelope_region` (``run_certified``: a number to tune β with, certified over
    a region the run was only sampled to stay in)."""
    der = _substitute_parameters(der)   # [parameters] at the spec's values
    p = der.problem
    region = region or default_region(der)
    notes: list[str] = []
    sampled = sampled_weaker = None
    if metrics is not None:
        if p.kernel_dynamics == "double" and "gain_ratio_max" in metrics:
            sampled = metrics["gain_ratio_max"]     # double, and law extension
        elif p.dynamics == "single" and "max_phi_l1" not in metrics:
            notes.append("the run recorded no ‖φ_i‖₁ samples (law with another kernel)")
        elif p.dynamics == "single":
            sampled = max(metrics["max_phi_l1"])
            sampled_weaker = max(metrics["max_phi_linf"])
        else:
            sampled = metrics["gain_ratio_max"]
    lam0, lam_path = lambda2_bounds(x0, p.swarm.R, p.N)
    if p.dynamics == "single" and p.kernel_dynamics == "double":
        # law extension: Theorem theoremswarmdouble on the closed loop (x, z)
        notes.append("law extension: the condition of Theorem theoremswarmdouble with the "
                     "double-integrator phi_i at the internal velocity; sampled along the run "
                     "only (no interval certificate for this law)")
        return GainReport("double", p.gains.beta, "beta >= |(Pi x I_m) Phi|_2 / sqrt(lambda_2(L))"
                          " (Theorem theoremswarmdouble, law extension)",
                          region.describe(p.N, p.swarm.R), None, None, sampled, None, lam0,
                          lam_path, None, tuple(notes))
    lam = None
    if p.dynamics == "double" and certify:
        lam, why = choose_lambda2(lam0, lam_path, connectivity)

    def certified(reg: Region, progress=None):
        """(required β certified over ``reg``, aux, the region used, notes): aux is the
        weaker bound |φ_i|_∞ (single) or the numerator sup ‖(Π⊗I)Φ‖₂ (double, whose
        requirement divides it by √λ chosen above)."""
        if p.dynamics == "single":
            cert, weak, reg, extra = certify_single(der, assumptions, reg, progress=progress)
            return cert, weak, reg, extra
        num, reg, extra = certify_double(der, assumptions, reg, progress=progress)
        return (Bound(num.upper / math.sqrt(lam) * (1 + 1e-12),
                      num.attained / math.sqrt(lam) * (1 - 1e-12), num.agent, num.t,
                      num.converged, num.point), num, reg, extra)

    cert = weak = cert_path = None
    if certify:
        cert, aux, region, extra = certified(region, progress)
        notes += extra
        weak = aux if p.dynamics == "single" else None
        if p.dynamics == "double":
            num = aux
            cert_path = num.upper / math.sqrt(lam_path) * (1 + 1e-12)
            notes.append(why)
            if lam0 is not None and lam0 > 0 and lam != lam0:
                notes.append(f"with lambda2(G(0)) = {lam0:.6g} (not used, see above) the bound "
                             f"would be <= {num.upper / math.sqrt(lam0) * (1 + 1e-12):.6g}")
    run_desc = run_cert = None
    gap = _gap_note(cert, sampled, region, envelope)
    if gap is not None:
        notes.append(gap)
        if envelope is not None and not region.origin:
            guard.checkpoint("gain certificate over the run's envelope")
            env_region = envelope_region(envelope)
            run_cert, _, env_region, extra = certified(env_region)
            run_desc = _describe(env_region, p)
            notes += [f"run envelope: {n}" for n in extra
                      if not n.startswith("components of") and not n.startswith("witness")]
    return GainReport(p.dynamics, p.gains.beta, cond_for(p.dynamics), _describe(region, p),
                      cert, weak, sampled, sampled_weaker, lam0, lam_path, cert_path,
                      tuple(notes), run_desc, run_cert)


def cond_for(dynamics: str) -> str:
    """The gain condition the report checks, in words."""
    if dynamics == "single":
        return "beta >= |phi_i|_1 for all i, t (Theorem theoremswarm)"
    return "beta >= |(Pi x I_m) Phi|_2 / sqrt(lambda_2(L)) (Theorem theoremswarmdouble)"


def _describe(region: Region, p) -> str:
    desc = region.describe(p.N, p.swarm.R)
    if p.dynamics == "double":
        desc += f", |v_i - v*(t)|_inf <= {region.v_radius:.6g}"
    return desc


def _gap_note(cert: Bound | None, sampled: float | None, region: Region,
              envelope: Envelope | None) -> str | None:
    """Why the certified β is more than :data:`GAP_RATIO` × the sampled one, or None.

    The witness value ``cert.attained`` is the requirement evaluated (in interval
    arithmetic) at a point of the region, a rigorous lower bound on its sup there: when
    it too is above GAP_RATIO × sampled, no certificate over this region can close the
    gap; what is missing is a smaller region that every run stays in, which the paper
    does not give (positions: N R, the Remark after Theorem theoremswarm; velocities:
    none).  Otherwise the gap is the bound's own looseness."""
    if cert is None or sampled is None or not sampled > 0 or not math.isfinite(cert.upper) \
            or cert.upper <= GAP_RATIO * sampled:
        return None
    ratio = cert.upper / sampled
    if cert.attained > GAP_RATIO * sampled:
        text = (f"certified / sampled = {ratio:.3g}: the gap is the region's, not the bound's: "
                f"the requirement is {cert.attained:.6g} at a point of the region (the witness, "
                f"{cert.attained / sampled:.3g} x the sampled value), so no certificate over "
                f"this region can be below it.  The missing fact is a smaller region that every "
                f"run stays in: the paper gives none (positions: |x_i - x*| < N R from the "
                f"Remark after Theorem theoremswarm; velocities: no bound)"
                + (f"; this region is the box |x_k| <= {region.radius:g}, not even that ball"
                   if region.kind == "box" else ""))
    else:
        text = (f"certified / sampled = {ratio:.3g} while the witness attains "
                f"{cert.attained:.6g}: the gap is mostly the bound's looseness (interval "
                f"enclosures, components bounded separately)")
    if envelope is not None and not region.origin:
        text += ("; so it is certified again over the simulated run's envelope "
                 f"(x {RUN_FACTOR:g}, the line 'certified over the run's envelope'; "
                 "`--region run` certifies over it alone)")
    elif envelope is None:
        text += "; with a simulated run, `--region run` certifies over the run's envelope"
    return text
