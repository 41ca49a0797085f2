"""Markdown and terminal renderings of runs (the `report.md` of `tvswarm paper`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from symbolic.spacing import spacing_text
from verify.report.hints import run_hints
from verify.sim.pipeline import RunResult


def _fmt(x, digits=4) -> str:
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v, 3) for v in x) + "]"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return str(x)
    if not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"


SUMMARY_COLUMNS = (
    ("spec", lambda m: m["spec"]),
    ("status", lambda m: m["status"]),
    ("t reached", lambda m: _fmt(m["t_end_reached"])),
    ("centre err (tail max)", lambda m: _fmt(m["center_error_tail_max"], 3)),
    ("vel err (tail max)", lambda m: _fmt(m.get("velocity_error_tail_max"), 3)),
    ("min distance", lambda m: _fmt(m["min_distance"], 3)),
    ("edges lost", lambda m: str(m["edges_lost"])),
    ("min λ₂", lambda m: _fmt(m["lambda2_min"], 3)),
    ("formation", lambda m: _formation_short(m)),
    ("β", lambda m: _fmt(m["beta"])),
    ("β needed (sampled)", lambda m: _fmt(sampled_requirement(m), 3)),
    ("wall s", lambda m: _fmt(m["wall_seconds"], 3)),
)


def _formation_short(m: dict) -> str:
    """The summary table's word on the formation (verify.sim.metrics.formation_verdict)."""
    if m.get("formation_reached"):
        return f"reached t≈{m['formation_reached_at']:.3g}"
    if m.get("formation_frozen_at") is not None:
        return f"froze t≈{m['formation_frozen_at']:.3g}"
    v = m.get("formation_verdict")
    return "—" if v is None else ("not reached" if v.startswith("not reached") else v)


def sampled_requirement(m: dict) -> float:
    """The β the theorem requires, sampled along the run (single: max_i,t ‖φ_i‖₁;
    double: max_t ‖(Π⊗I)Φ‖₂/√λ₂; law estimator: the estimator's ½ Σ_i |ṙ_i − mean ṙ|)."""
    if "estimator_beta_required" in m:
        return m["estimator_beta_required"]
    return max(m["max_phi_l1"]) if m["dynamics"] == "single" else m["gain_ratio_max"]


def run_warnings(r: RunResult, gains=None) -> list[str]:
    """What the reader must know before trusting a run: the theorem does not apply (a
    premise on the costs fails), or β is below the requirement sampled along the run (or
    the certified one, when ``gains``, a verify.theory.gains.GainReport, is given)."""
    m = r.metrics.values
    law = r.problem.law
    out = [f"{r.problem.name}: Theorem {thm} does not apply to these costs "
           f"({'; '.join(reasons)}): the run explores, it does not test the theorem"
           if law.is_default or thm == ESTIMATOR_THEOREM else
           f"{r.problem.name}: the printed law's Theorem {thm} does not apply to these costs "
           f"({'; '.join(reasons)}); the law {law.label} is judged by its own proof (the "
           f"'law' line)"
           for thm, (ok, reasons) in _applies_map(r).items() if not ok]
    need = sampled_requirement(m)
    thm = ("theoremswarm" if m["dynamics"] == "single" else "theoremswarmdouble") \
        if "estimator_beta_required" not in m else ESTIMATOR_THEOREM
    if math.isfinite(need) and m["beta"] < need:
        out.append(f"{r.problem.name}: gains.beta = {m['beta']:g} is below the requirement "
                   f"sampled along this run ({need:.4g}): the gain condition of Theorem "
                   f"{thm} is violated")
    if gains is not None and gains.certified is not None:
        up = gains.certified.upper
        if not math.isfinite(up):
            out.append(f"{r.problem.name}: the required beta could not be certified over "
                       f"{gains.region} (bound inf)")
        elif m["beta"] < up:
            out.append(f"{r.problem.name}: gains.beta = {m['beta']:g} is below the certified "
                       f"requirement {up:.4g} over {gains.region}")
    return out


#: the estimator laws' theorem (docs/design.md, "Estimator laws"; not in the paper)
ESTIMATOR_THEOREM = "estimator"


def _applies_map(r: RunResult) -> dict:
    """Theorem → (applies, reasons) for the run's law: the paper's theorems from the
    assumption report, or for an estimator law its own hypotheses (as1 and x*: no shared
    Hessian needed)."""
    a = r.assumptions
    if r.problem.law.program(r.problem.dynamics).estimator is None or getattr(a, "skipped", False):
        return a.applies
    bad = [f"{'agent ' + str(v.agent) + ': ' if v.agent is not None else ''}{v.label} "
           f"{'fails' if v.holds is False else 'not decided'}"
           for v in a.verdicts if v.label in ("as1", "x*-exists") and v.holds is not True]
    return {ESTIMATOR_THEOREM: (not bad, bad)}


def _applies(r: RunResult) -> str:
    if getattr(r.assumptions, "skipped", False) or not r.assumptions.applies:
        return "not checked"
    applies = _applies_map(r)
    if not r.problem.law.is_default and ESTIMATOR_THEOREM not in applies:
        return "its own proof"          # a [law] is judged by its proof (verify.report.hints)
    return "yes" if all(ok for ok, _ in applies.values()) else "NO"


def summary_table(results: list[RunResult], warnings: bool = True) -> str:
    """One row per run; below it, the warnings of :func:`run_warnings`."""
    rows = [[name for name, _ in SUMMARY_COLUMNS] + ["theorem applies"]]
    rows += [[fn(r.metrics.values) for _, fn in SUMMARY_COLUMNS] + [_applies(r)] for r in results]
    widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)) for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    if warnings:
        lines += [f"warning: {w}" for r in results for w in run_warnings(r)]
    return "\n".join(lines)


def _md_table(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def run_section(r: RunResult, base: Path, title: str, extra_md: str = "") -> str:
    p, m = r.problem, r.metrics.values
    rel = lambda path: Path(path).resolve().relative_to(base.resolve()).as_posix()
    params = [("dynamics", p.dynamics), ("agents N", p.N), ("state", ", ".join(p.state)),
              ("cost f_i", f"`{p.costs[0].source}`"), ("α", p.gains.alpha), ("β", p.gains.beta)]
    if p.gains.tau is not None:
        params.append(("τ", p.gains.tau))
    spacing = ("d", p.swarm.d) if p.swarm.uniform else ("d_ij", spacing_text(p.swarm, p.N))
    params += [("R", p.swarm.R), spacing, ("potential", p.swarm.potential.kind),
               ("t_end", p.simulation.t_end), ("dt", p.simulation.dt),
               ("integrator", p.simulation.integrator), ("seed", p.simulation.seed),
               ("x*(t)", m["xstar_method"])]
    metric_rows = [
        ("status", m["status"] + (f" — {m['message']}" if m["status"] != "ok" else "")),
        ("centre error ‖mean x_i − x*‖, tail max (last 25%)", _fmt(m["center_error_tail_max"])),
    ]
    if p.dynamics == "double":
        metric_rows += [("velocity error max_i ‖v_i − v*‖, tail max", _fmt(m["velocity_error_tail_max"])),
                        ("‖mean v_i − v*‖, tail max", _fmt(m["velocity_center_error_tail_max"])),
                        ("max over time of ‖(Π⊗I)Φ‖₂/√λ₂ (β must be ≥)", _fmt(m["gain_ratio_max"]))]
    else:
        metric_rows += [("max over time of ‖φ_i‖₁ per agent (β must be ≥)", _fmt(m["max_phi_l1"])),
                        ("max over time of ‖φ_i‖_∞ per agent", _fmt(m["max_phi_linf"]))]
    w1 = np.asarray(m["W1"], float)
    w1_label = ("W1 first → last (corrected S_i = −H_i⁻¹(∂∇f_i/∂t + ∇f_i); the printed + sign "
                "is refuted)" if p.dynamics == "double" else "W1 first → last")
    if w1.size:
        metric_rows.append((w1_label, f"{_fmt(float(w1[0]))} → {_fmt(float(w1[-1]))}"))
    if "formation_verdict" in m:
        metric_rows.append((f"formation: initial pairs' mean \\|r_ij − d_ij\\| vs tolerance "
                            f"{_fmt(m['formation_tol'], 3)}",
                            m["formation_verdict"].replace("|", "\\|")))
    metric_rows += [("min distance over neighbour pairs", _fmt(m["min_distance"])),
                    ("initial edges lost", m["edges_lost"]),
                    ("min λ₂ of the neighbour graph", _fmt(m["lambda2_min"])),
                    ("sign switches (total)", m["sign_switches_total"]),
                    ("wall time of the C loop [s]", _fmt(m["wall_seconds"], 3)),
                    ("agent-steps per second", _fmt(m["agent_steps_per_second"], 3))]
    figs = "\n\n".join(f"![{name}]({rel(path)})" for name, path in r.figures.items())
    notes = r.plot_notes
    if notes:
        figs += "\n\nNot drawn: " + "; ".join(notes) + "."
    warn = "\n".join(f"> **Warning:** {w}" for w in run_warnings(r))
    hints = "\n".join(f"> **Hint:** {h.removeprefix('hint: ')}" for h in run_hints(r))
    return "\n\n".join([
        f"## {title}",
        *([warn] if warn else []),
        *([hints] if hints else []),
        _md_table(["parameter", "value"], params),
        "### Assumptions\n\n```\n" + r.assumptions.to_text() + "\n```",
        "### Metrics (measured, not asserted)\n\n" + _md_table(["metric", "value"], metric_rows),
        claims_markdown(r),
        extra_md,
        "### Figures\n\n" + figs,
    ])


TRACK_TOL = 1e-3   # relative to 1 + max_t |x*(t)| (resp. |v*(t)|)


def paper_claims(r: RunResult) -> list[tuple[str, str, str]]:
    """The conclusions (and the gain hypothesis) of the theorem the run exercises,
    each with what this run measured and whether it held *in this run*."""
    import numpy as np
    p, m = r.problem, r.metrics.values
    thm = "theoremswarm" if p.dynamics == "single" else "theoremswarmdouble"
    rows = []
    ok = m["status"] == "ok"
    rows.append((f"{thm}: no inter-agent collision",
                 f"min distance {_fmt(m['min_distance'], 3)}",
                 "holds in this run" if ok and m["min_distance"] > 0 else "FAILS in this run"))
    rows.append((f"{thm}: connectivity maintained",
                 f"{m['edges_lost']} initial edges lost, min λ₂ {_fmt(m['lambda2_min'], 3)}",
                 "holds in this run" if m["edges_lost"] == 0 and m["lambda2_min"] > 0 else
                 "FAILS in this run"))
    scale = 1.0 + float(np.nanmax(np.linalg.norm(r.optimal.x, axis=1)))
    err = m["center_error_tail_max"]
    rows.append((f"{thm}: the centre of the agents tracks x*(t) (Eq. xvbound)",
                 f"max ‖mean x_i − x*‖ over the last 25% = {_fmt(err, 3)} "
                 f"(tolerance {TRACK_TOL:g}·(1 + max‖x*‖) = {TRACK_TOL * scale:.3g})",
                 "holds in this run" if ok and err <= TRACK_TOL * scale else
                 "does NOT hold in this run"))
    if p.dynamics == "double":
        vscale = 1.0 + float(np.nanmax(np.linalg.norm(r.optimal.v, axis=1)))
        verr = m["velocity_error_tail_max"]
        rows.append((f"{thm}: velocities track v*(t)",
                     f"max_i ‖v_i − v*‖ over the last 25% = {_fmt(verr, 3)} "
                     f"(tolerance {TRACK_TOL * vscale:.3g})",
                     "holds in this run" if ok and verr <= TRACK_TOL * vscale else
                     "does NOT hold in this run"))
        need = m["gain_ratio_max"]
        rows.append((f"{thm} hypothesis: β ≥ ‖(Π⊗I)Φ‖₂/√λ₂",
                     f"β = {_fmt(m['beta'])}, max over the run {_fmt(need, 4)}",
                     "met along this run" if m["beta"] >= need else "VIOLATED along this run"))
    else:
        need = max(m["max_phi_l1"])
        weak = max(m["max_phi_linf"])
        rows.append((f"{thm} hypothesis: β ≥ ‖φ_i‖₁ for all i, t",
                     f"β = {_fmt(m['beta'])}, max over agents and the run {_fmt(need, 4)} "
                     f"(‖φ_i‖_∞: {_fmt(weak, 4)})",
                     "met along this run" if m["beta"] >= need else
                     "VIOLATED along this run (by the paper's own parameters)" if p.name.startswith("paper")
                     else "VIOLATED along this run"))
    return rows


def claims_markdown(r: RunResult) -> str:
    rows = paper_claims(r)
    return "### The paper's claims against this run\n\n" + _md_table(
        ["claim", "measured", "verdict"], rows)


def findings_text(results: list[RunResult]) -> str:
    """One line per claim that did not hold in a run (empty if all held)."""
    lines = []
    for r in results:
        for claim, measured, verdict in paper_claims(r):
            if not verdict.startswith(("holds", "met")):
                lines.append(f"{r.problem.name}: {claim} — {verdict}: {measured}")
    return "\n".join(lines)
