"""`tvswarm check`: every proof step with a verdict, and the gain report.

Verdicts (see :mod:`verify.theory.proofs.claims`): ``proved`` — an identity SymPy reduces
to 0 (generically and on the spec's costs) or an inequality reduced to known ones;
``refuted`` — a concrete counterexample, confirmed exactly; ``numerical`` — holds on
every sampled point, not proved; ``assumed`` — a hypothesis of the theorem;
``not applicable`` — the spec does not meet a premise the step needs.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from symbolic.assumptions import AssumptionReport, check_assumptions
from symbolic.derive import Derivation, derive
from symbolic.spec import Problem
from verify.theory.gains import GainReport, Region, default_region, gain_report


@dataclass(frozen=True)
class CheckReport:
    problem: Problem
    claims: tuple
    gains: GainReport
    assumptions: AssumptionReport

    def to_dict(self) -> dict:
        return {"spec": self.problem.name, "dynamics": self.problem.dynamics,
                "claims": [claim_dict(c) for c in self.claims],
                "gains": self.gains.to_dict(),
                "assumptions": self.assumptions.to_dict()}

    def to_text(self) -> str:
        rows = [(c.theorem, c.step, c.verdict, _short(c.claim, 60), _short(_evidence(c), 90))
                for c in self.claims]
        head = ("theorem", "step", "verdict", "claim", "evidence")
        widths = [max(len(str(r[k])) for r in rows + [head]) for k in range(5)]
        widths[3], widths[4] = min(widths[3], 60), min(widths[4], 90)
        fmt = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths))
        lines = [f"# tvswarm check: {self.problem.name} ({self.problem.dynamics} integrator)", "",
                 fmt(head), "  ".join("-" * w for w in widths)]
        lines += [fmt(r) for r in rows]
        corrections = [c for c in self.claims if c.correction is not None]
        if corrections:
            lines += ["", "corrections found for refuted steps:"]
            for c in corrections:
                k = c.correction
                lines.append(f"  {c.step}: {k.change} -> step {k.verdict}; downstream: "
                             + ", ".join(f"{a} {b}" for a, b in k.downstream)
                             + ("" if k.complete else " (does not repair every dependent step)"))
        refuted = [c for c in self.claims if c.verdict == "refuted"]
        if refuted:
            lines += ["", "counterexamples:"]
            for c in refuted:
                lines.append(f"  {c.step}: {_evidence(c)}")
        lines += ["", self.gains.to_text(), "", self.assumptions.to_text()]
        return "\n".join(lines)

    def to_markdown(self) -> str:
        out = ["### Proof steps (`tvswarm check`)", "",
               "| theorem | step | verdict | claim | evidence |", "|---|---|---|---|---|"]
        for c in self.claims:
            ev = _evidence(c)
            if c.correction is not None:
                ev += f" — **correction:** {c.correction.change} ({c.correction.verdict})"
            out.append(f"| {c.theorem} | {c.step} | **{c.verdict}** | {_md(c.claim)} | {_md(ev)} |")
        out += ["", "### Gain condition", "", "```", self.gains.to_text(), "```"]
        return "\n".join(out)


def _evidence(c) -> str:
    if c.counterexample is not None and c.verdict == "refuted":
        return c.counterexample.to_text()
    return c.evidence


def _short(s: str, n: int) -> str:
    s = " ".join(str(s).split())
    return s if len(s) <= n else s[: n - 1] + "…"


def _md(s: str) -> str:
    return " ".join(str(s).split()).replace("|", "\\|")


def claim_dict(c) -> dict:
    d = {"theorem": c.theorem, "step": c.step, "claim": c.claim, "verdict": c.verdict,
         "evidence": _evidence(c), "hypotheses": list(c.hypotheses),
         "downstream": list(c.downstream)}
    if c.correction is not None:
        k = c.correction
        d["correction"] = {"change": k.change, "verdict": k.verdict,
                           "downstream": [list(x) for x in k.downstream],
                           "complete": k.complete, "evidence": k.evidence}
    if c.counterexample is not None:
        d["counterexample"] = {"N": c.counterexample.N, "m": c.counterexample.m,
                               "values": dict(c.counterexample.values),
                               "relation": c.counterexample.relation,
                               "lhs": c.counterexample.lhs, "rhs": c.counterexample.rhs}
    return d


def proof_claims(der: Derivation) -> tuple:
    from verify.theory.proofs.engine import check_proofs
    return check_proofs(der)


def run_check(problem: Problem, *, region: Region | None = None, simulate: bool = True,
              der: Derivation | None = None, metrics: dict | None = None, x0=None,
              log=lambda msg: None) -> CheckReport:
    """All claims of both proofs on the spec's costs, and the gain report (sampled
    along a simulated run of the spec unless ``simulate`` is False or ``metrics`` are
    given)."""
    der = der or derive(problem)
    assumptions = check_assumptions(der)
    log(f"[{problem.name}] checking proof steps ...")
    claims = proof_claims(der)
    if simulate and metrics is None:
        from verify.sim.pipeline import run_spec
        log(f"[{problem.name}] simulating for the sampled gain condition ...")
        with tempfile.TemporaryDirectory() as tmp:
            r = run_spec(problem, Path(tmp), der=der, log=log)
        metrics, x0 = r.metrics.values, r.trajectory.x[0]
    log(f"[{problem.name}] certifying the gain condition (interval branch and bound) ...")
    gains = gain_report(der, assumptions, region=region or default_region(der),
                        metrics=metrics, x0=x0)
    return CheckReport(problem, tuple(claims), gains, assumptions)


def check_report_markdown(der: Derivation, result) -> str:
    """The check section of `report.md` for one run of `tvswarm paper`."""
    rep = run_check(result.problem, der=der, metrics=result.metrics.values,
                    x0=result.trajectory.x[0], simulate=False)
    return rep.to_markdown()
