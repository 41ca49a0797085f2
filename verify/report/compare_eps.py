"""``tvswarm compare --epsilon E1,E2,...``: the measured tracking error of each
boundary-layer law (every smoothing block of symbolic.law.blocks) against ε, with the
checker's bound beside it where it derives one.

The only ε-dependent step the checker proves is ``T1.Wdot.bound.eps`` (single
integrator, the printed sign placement): Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β) + βNmκε, κ the
smoothing block's (sat 1/4, tanh 1/e).  That is a residual on Ẇ, not a bound on the tracking error: the table says
so, and says "no bound derived" for every other law (double integrator, pairwise, ...).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbolic.spec import Problem
from verify.report.plots import pyplot

SEP = "@eps="


def _centre_key(doc_or_metrics: dict) -> str:
    return ("weighted_center_error_tail_max" if "weighted_center_error_tail_max" in doc_or_metrics
            else "center_error_tail_max")


def groups(names) -> dict[str, list[tuple[float, str]]]:
    """``{base law: [(ε, run name), ...] sorted by ε}`` for the runs named ``LAW@eps=E``."""
    out: dict[str, list[tuple[float, str]]] = {}
    for n in names:
        if SEP in n:
            base, e = n.split(SEP, 1)
            out.setdefault(base, []).append((float(e), n))
    return {b: sorted(v) for b, v in out.items()}


def bound_text(problem: Problem, law, eps: float) -> str:
    """The checker's ε-dependent bound for ``law`` at ``eps``, or "no bound derived"."""
    from verify.theory.proofs.laws import layer_kappa
    kappa = layer_kappa(law, problem.dynamics)
    if kappa is None:
        return "no bound derived"
    r = problem.gains.beta * problem.N * problem.m * kappa * eps
    return f"Ẇ residual βNmκε = {r:.3g} (T1.Wdot.bound.eps; not a tracking bound)"


def kappa_text() -> str:
    """κ of every smoothing block, from the blocks (symbolic.law.blocks)."""
    from symbolic.law.blocks import smoothings
    return "; ".join(f"κ = {b.kappa} ≈ {float(b.kappa):.4g} ({b.short})" for b in smoothings())


def eps_markdown(problem: Problem, doc: dict) -> str:
    """The table of centre tail error and sign switches per second against ε."""
    from .compare import law_problem
    rows = ["Each boundary-layer law at each ε of `--epsilon` (same start and horizon; "
            "tail = last 25 % of the horizon). The checker's only ε-dependent step is "
            "`T1.Wdot.bound.eps` (single integrator, printed sign placement): Ẇ ≤ "
            f"Σ‖s_i‖₁(‖φ_i‖₁ − β) + βNmκε, {kappa_text()}. That bounds a "
            "residual on Ẇ (W may grow at most that fast inside the layer), not the "
            "tracking error; for every other law no ε-dependent bound is derived.", "",
            "| law | ε | status | centre tail max | velocity spread tail max | min distance "
            "| sign switches / s | bound |",
            "|---|---|---|---|---|---|---|---|"]
    for base, runs in groups(doc["laws"]).items():
        law = law_problem(problem, base).law
        for eps, name in runs:
            e = doc["laws"][name]
            m = e["metrics"]
            c = m.get(_centre_key(m))
            sw = m.get("sign_switches_per_second")
            rows.append(f"| {base} | {eps:g} | {e['status']} | {_g(c)} | "
                        f"{_g(m.get('velocity_error_tail_max'))} | {_g(m.get('min_distance'))} | "
                        f"{_g(sw)} | "
                        f"{bound_text(problem, law, eps)} |")
    return "\n".join(rows)


def _g(v) -> str:
    return "-" if v is None else f"{v:.3g}"


def eps_figure(problem: Problem, results: dict, out: Path) -> dict[str, str]:
    """``compare_epsilon.png``: centre tail error (and the velocity spread, double
    integrator) and sign switches per second against ε (log-log), per boundary-layer
    law."""
    g = groups(results)
    if not g:
        return {}
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for base, runs in g.items():
        eps = np.array([e for e, _ in runs])
        ms = [results[n].metrics.to_dict() for _, n in runs]
        c = np.array([m.get(_centre_key(m), np.nan) for m in ms], dtype=float)
        sw = np.array([m.get("sign_switches_per_second", np.nan) for m in ms], dtype=float)
        line, = a1.loglog(eps, np.maximum(c, 1e-16), "o-", label=f"{base}: centre")
        vel = np.array([m.get("velocity_error_tail_max", np.nan) for m in ms], dtype=float)
        if np.isfinite(vel).any():
            a1.loglog(eps, np.maximum(vel, 1e-16), "s--", color=line.get_color(),
                      label=f"{base}: velocity spread")
        a2.loglog(eps, np.maximum(sw, 1e-3), "o-", label=base)
    a1.set_xlabel("ε")
    a1.set_ylabel("tail max")
    a2.set_xlabel("ε")
    a2.set_ylabel("sign switches / s (floor 1e-3)")
    a1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "compare_epsilon.png", dpi=110)
    plt.close(fig)
    return {"epsilon": "compare_epsilon.png"}
