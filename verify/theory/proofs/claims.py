"""The records the proof checks produce.

A :class:`Claim` is one step of a proof of the paper (Theorem ``theoremswarm``,
Theorem ``theoremswarmdouble`` or a Remark), checked mechanically:

* ``verdict`` is the step's own inference (is the line valid from its stated premises):

  - ``"proved"``: a general argument — an identity reduced to 0 / an inequality reduced to
    known ones for every N and m (index-free, scalar statements), or, on a spec, for the
    spec's own N and m with *every* agent (``scope`` says which); an argument resting on
    a cited standard theorem names it in ``scope`` (only Lemma eigvalue: "general, citing
    the spectral theorem (Courant–Fischer)");
  - ``"checked"``: the same reduction, but only for bounded instances (``scope``, e.g.
    "N ≤ 4, m ≤ 2"); never shown as "proved";
  - ``"refuted"``: a counterexample confirmed exactly / with ``evalf(50)``; ``reading``
    says under which reading (strict vs non-strict, ...) and ``standing`` whether the
    counterexample meets the paper's standing assumptions (as1, premise, defswarm);
  - ``"numerical"``: holds at ≥ :data:`MIN_SAMPLES` sampled points meeting the
    hypotheses for every case tested (fewer: ``"not established"``);
  - ``"assumed"``: a hypothesis or definition the proof uses;
  - ``"not applicable"``: the user's spec does not meet a premise the step needs;
  - ``"not established"``: nothing conclusive (too few samples, time budget exhausted,
    agents not checked, a solve that failed); the reason is in ``evidence``.
* ``status`` (set by :func:`verify.theory.proofs.status.propagate`) is the conclusion's
  status for the spec, propagated through the claim graph.
* ``correction`` is set when a refuted step was repaired by a small change, with the
  verdict of the corrected step and of the steps that depend on it.
* ``counterexample`` carries the numbers (re-checkable with
  :func:`verify.theory.proofs.checks.recheck`).

Names in counterexamples: ``x{i}_{k}``, ``v{i}_{k}`` are coordinate k of the position and
velocity of agent i (1-based; on a spec, k indexes the spec's ``state``), ``xd{i}_{k}`` /
``vd{i}_{k}`` are ẋ and v̇ where a step leaves them free, ``g{i}_{k}(t)``,
``g{i}_{k}'(t)``, ``g{i}_{k}''(t)`` the values of g_{i,k} and its t-derivatives at the
instant considered, ``sigma, alpha, beta, tau, c, a`` the constants, ``t`` the time (only
for a spec's own, explicit g).  V_ij and its derivatives are those of ``potential``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from symbolic.reporting import TextAsMarkdown

PROVED = "proved"
REFUTED = "refuted"
NUMERICAL = "numerical"
ASSUMED = "assumed"
NOT_APPLICABLE = "not applicable"
CHECKED = "checked"
NOT_ESTABLISHED = "not established"
VERDICTS = (PROVED, CHECKED, REFUTED, NUMERICAL, ASSUMED, NOT_APPLICABLE, NOT_ESTABLISHED)
POSITIVE = (PROVED, CHECKED, NUMERICAL)
#: "numerical" needs at least this many sampled points that meet the hypotheses, for
#: every (N, m) case sampled; below it the verdict is "not established".
MIN_SAMPLES = 5


def verdict_text(verdict: str, scope: str = "") -> str:
    """The verdict as shown: "checked for N ≤ 4, m ≤ 2", "proved (the spec: N=6, m=2)"."""
    if verdict == CHECKED:
        return f"checked for {scope}" if scope else "checked (bounded instances)"
    if verdict == PROVED and scope:
        return f"proved ({scope})"
    return verdict


@dataclass(frozen=True)
class Counterexample(TextAsMarkdown):
    """Numbers a reader can plug in.  ``check`` names the builder of the claimed
    relation (``lhs rel rhs``) and ``variant`` the options it was called with, so the
    same expressions can be rebuilt and re-evaluated exactly."""

    check: str
    variant: tuple[tuple[str, object], ...]
    N: int
    m: int
    values: tuple[tuple[str, str], ...]
    relation: str            # "==", "<=", "<", "finite", "infinite", "typed"
    lhs: str
    rhs: str
    source: str = "generic"  # "generic" or "spec <name>"
    note: str = ""
    potential: str = ""      # the concrete V used for V_ij and its derivatives, if any

    def to_dict(self) -> dict:
        return {"N": self.N, "m": self.m, "values": dict(self.values), "relation": self.relation,
                "lhs": self.lhs, "rhs": self.rhs, "source": self.source, "note": self.note,
                "potential": self.potential}

    def to_text(self) -> str:
        vals = ", ".join(f"{k}={v}" for k, v in self.values)
        rel = {"==": "=", "<=": "≤", "<": "<"}.get(self.relation, self.relation)
        head = f"N={self.N}, m={self.m}" + (f", {vals}" if vals else "")
        if self.potential:
            head += f" [potential: {self.potential}]"
        if self.relation == "typed":
            return f"{head}: {self.lhs}"
        if self.relation in ("finite", "infinite"):
            return f"{head}: claimed {self.relation}, got {self.lhs}" + \
                (f" ({self.note})" if self.note else "")
        return f"{head}: claimed lhs {rel} rhs, got lhs = {self.lhs}, rhs = {self.rhs}" + \
            (f" ({self.note})" if self.note else "")


@dataclass(frozen=True)
class Correction:
    """A small change that repairs a refuted step."""

    change: str
    verdict: str                                   # verdict of the corrected step
    downstream: tuple[tuple[str, str], ...]        # (claim id, verdict after the change)
    complete: bool                                 # step and every dependent step hold
    evidence: str = ""
    tried: tuple[tuple[str, str], ...] = ()        # other candidates and their outcome


@dataclass(frozen=True)
class Claim:
    theorem: str
    step: str
    claim: str
    hypotheses: tuple[str, ...]
    verdict: str
    evidence: str
    correction: Correction | None
    downstream: tuple[str, ...]
    id: str = ""
    counterexample: Counterexample | None = None
    checker: str = ""
    scope: str = ""            # what a proved / checked verdict covers
    reading: str = ""          # refutations: the reading used (strict vs non-strict, ...)
    standing: bool | None = None   # refutations: counterexample meets standing assumptions
    status: object = None      # verify.theory.proofs.status.Status, set by propagate()

    @property
    def verdict_text(self) -> str:
        return verdict_text(self.verdict, self.scope)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: must be one of {VERDICTS}, got {self.verdict!r}")


@dataclass(frozen=True)
class CheckResult:
    """What one checker returns."""

    verdict: str
    evidence: str
    counterexample: Counterexample | None = None
    cases: tuple[tuple[int, int, str], ...] = field(default=())
    scope: str = ""

    @property
    def holds(self) -> bool:
        return self.verdict in POSITIVE
