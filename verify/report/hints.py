"""What a run means for the user's question, in a few lines beside the metrics: the
spec's law with its own target and conclusion, the law that repairs a printed law whose
premise fails only by σ, and why a formation froze.

Every hint rests on a measurement that is documented and tested
(docs/explanation/simulation.md, tests/test_hints.py), never on a guess."""

from __future__ import annotations

from symbolic.law import WEIGHTED_REMEDY, target
from verify.sim.pipeline import RunResult

#: The measured example behind the frozen-formation hint for velocity sign terms:
#: examples/paper_double.toml over t_end = 10 (dt = 1e-3), mean |r_ij − d_ij| at the end
#: (tests/test_hints.py measures it again).
FROZEN_EXAMPLE = ("examples/paper_double.toml over 10 s: β = 20 froze at t ≈ 0 with mean "
                  "|r_ij − d_ij| = 1.39, β = 1 settled to 0.90")


def law_line(r: RunResult, proof: dict | None) -> str:
    """The spec's law, its own target metric measured on the run, and the status of the
    conclusion its proof draws (``proof``: a :func:`verify.report.law_proofs.law_proof`
    entry, or None when it was not checked)."""
    law, m = r.problem.law, r.metrics.values
    t = target(law, r.problem.dynamics)
    value = m.get(t.metric)
    shown = "—" if value is None else f"{value:.3g}"
    if proof is None:
        concl = "not checked"
    elif "conclusions" in proof:
        concl = proof["conclusions"].get(t.conclusion, "not derived")
    else:
        concl = proof.get("status", "not checked")
    line = (f"law {law.label}: its target is the {t.name}: {t.name} error (tail max) {shown}; "
            f"its conclusion '{t.conclusion}': {concl} (the law's own proof, checked on this "
            f"run)")
    if t.metric != "center_error_tail_max":
        line += (f"; the plain centre error {m['center_error_tail_max']:.3g} is not this law's "
                 f"target")
    return line


def remedy_hint(r: RunResult) -> str | None:
    """For the printed law whose theorem does not apply only because σ differs between
    agents with constant Hessians A_i: the law that tracks x* there (its weighted centre;
    measured on examples/weighted_single.toml, docs/results/laws.md)."""
    p, m = r.problem, r.metrics.values
    blocks = WEIGHTED_REMEDY.get(p.dynamics)
    failed = [thm for thm, (ok, _) in r.assumptions.applies.items() if not ok]
    if not p.law.is_default or not failed or blocks is None \
            or "weighted_center_error" not in m:         # present iff every A_i is constant
        return None
    toml = "[" + ", ".join(f'"{b}"' for b in blocks) + "]"
    return (f"hint: the Hessians A_i are constant, so what fails is one σ shared by every "
            f"agent, which no gain repairs; [law] blocks = {toml} makes the weighted centre "
            f"(ΣA_i)⁻¹ΣA_i x_i track x* (weighted centre error of this run, under the printed "
            f"law: {m['weighted_center_error_tail_max']:.3g}); compare them with `tvswarm "
            f"compare SPEC --laws paper,{'+'.join(blocks)} --out DIR`")


def formation_hint(r: RunResult) -> str | None:
    """Why the formation froze, from what is known about this run: too many pairs for
    one spacing in m dimensions, and (velocity sign terms) a β that locks the relative
    velocities (:data:`FROZEN_EXAMPLE`)."""
    p, m = r.problem, r.metrics.values
    if m.get("formation_frozen_at") is None:
        return None
    why = []
    pairs, full = m.get("formation_pairs", 0), p.N * (p.N - 1) // 2
    if m.get("spacing_uniform") and p.N > p.m + 1 and pairs == full:
        why.append(f"all {pairs} pairs were neighbours at t = 0 and are measured against one "
                   f"d, but at most m + 1 = {p.m + 1} agents can be mutually at one distance "
                   f"in {p.m} dimensions: not every pair can sit at d, so the mean has a floor "
                   f"above 0, which may lie above the tolerance whatever the gains (a [swarm] "
                   f"formation gives each pair its own d_ij)")
    if p.law.program(p.dynamics).kernel == "double":
        why.append(f"β's sign term on the relative velocities locks them once they agree, and "
                   f"the spacing stops where it is ({FROZEN_EXAMPLE}): a smaller β (within the "
                   f"gain condition) or a boundary block lets it settle further")
    if not why:
        return None
    return (f"hint: the formation froze at t ≈ {m['formation_frozen_at']:.3g} (mean "
            f"|r_ij − d_ij| {m['formation_error_mean'][-1]:.3g} > {m['formation_tol']:.3g}): "
            + "; ".join(why))


def run_hints(r: RunResult) -> list[str]:
    """The hints that apply to run ``r``."""
    return [h for h in (remedy_hint(r), formation_hint(r)) if h]
