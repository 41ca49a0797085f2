"""Two levels per claim: the step's own inference (``Claim.verdict``) and the
conclusion's status for the spec (``Claim.status``), propagated through the claim
graph, and the final status of each conclusion of Theorems theoremswarm and
theoremswarmdouble (centre tracks x*, velocities track v*, connectivity, collision
avoidance) with the chain of claims behind it.

Propagation rule (:func:`propagate`).  The premises of a claim are the claims listed in
:data:`PREMISES` plus every claim that names it in its ``downstream``.  Levels, best
first: ``holds`` > ``holds if corrected`` > ``checked`` > ``numerical`` > ``not
established``; ``fails`` and ``not applicable`` are terminal.

* own verdict → level: proved → holds, assumed → holds (the assumption is listed in
  ``assumes``), checked → checked (bounded instances only), numerical → numerical,
  refuted with a complete correction (the corrected step and every dependent step hold)
  → holds if corrected, other refuted → fails, not applicable → not applicable,
  not established → not established;
* a claim's status is the worst of its own level and its premises' statuses, except
  that a premise that fails, is not applicable or is not established makes the claim
  "not established" (never "holds"): the reason names the premise;
* cycles (the paper's continuity arguments) are cut: a premise reached again while it is
  being evaluated counts as "not established".
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from .claims import ASSUMED, CHECKED, NOT_APPLICABLE, NOT_ESTABLISHED, NUMERICAL, PROVED, REFUTED
from .estimator_graph import CONCLUSIONS as _ESTIMATOR_CONCLUSIONS
from .estimator_graph import PREMISES as _ESTIMATOR_PREMISES

HOLDS = "holds"
CORRECTED = "holds if corrected"
CHECKED_ONLY = "checked"
NUMERIC = "numerical"
OPEN = "not established"
FAILS = "fails"
NA = "not applicable"
LEVELS = (HOLDS, CORRECTED, CHECKED_ONLY, NUMERIC, OPEN, NA, FAILS)
_RANK = {lv: k for k, lv in enumerate(LEVELS)}

#: claim id → the claims its inference uses (in addition to the inverse of ``downstream``).
PREMISES: dict[str, tuple[str, ...]] = {
    # Theorem theoremswarm
    "T1.H.gradzero": ("T1.H.as1",),
    "T1.W": ("T1.H.defswarm",),
    "T1.Wdot.eq1": ("T1.H.defswarm", "T1.H.solutions"),
    "T1.Wdot.eq2": ("T1.Wdot.eq1", "T1.H.defswarm"),
    "T1.Wdot.loop": ("T1.Wdot.eq2", "T1.H.nbrsums"),
    "T1.Wdot.bound": ("T1.Wdot.loop", "L.holder"),
    "T1.Wdot.neg": ("T1.Wdot.bound", "T1.H.gain"),
    "T1.W.Linf": ("T1.W", "T1.Wdot.neg", "T1.H.solutions"),
    "T1.collision": ("T1.W.Linf", "T1.H.defswarm"),
    "T1.connectivity": ("T1.W.Linf", "T1.H.defswarm", "T1.H.G0"),
    "T1.Hequal": ("T1.H.premise",),
    "T1.local2": ("T1.W1dot.eq1", "T1.Hequal"),
    "T1.rond": ("T1.H.defswarm",),
    "T1.W1dot.fromsum": ("T1.local2", "T1.sum"),
    "T1.W1dot.loop": ("T1.H.solutions",),
    "T1.W1.conv": ("T1.W1dot.loop", "T1.W1"),
    "T1.sumx": ("T1.H.premise", "T1.W1.conv"),
    "T1.xvoptimal": ("T1.H.premise", "T1.H.as1", "T1.H.gradzero"),
    "T1.xvbound": ("T1.sumx", "T1.xvoptimal", "T1.W1.conv"),
    "R1.centre": ("T1.connectivity",),
    "R1.xstar": ("T1.xvbound", "R1.centre"),
    # Theorem theoremswarmdouble
    "T2.H.gradzero": ("T2.H.as1",),
    "T2.es.x": ("T2.cl.xdot",),
    "T2.es.pot": ("T2.H.defswarm",),
    "T2.es.v": ("T2.cl.all", "T2.es.pot", "T2.es.phi"),
    "T2.W": ("T2.H.defswarm",),
    "T2.dw.eq1": ("T2.es.x", "T2.es.v", "T2.H.solutions"),
    "T2.dw.eq2": ("T2.dw.eq1", "T2.H.defswarm"),
    "T2.dw.eq3": ("T2.dw.eq2", "T2.es.v"),
    "T2.dw.total": ("T2.H.nbrsums", "T2.H.solutions"),
    "T2.H.eigvalue": ("L.laplacian",),
    "T2.sgn3": ("T2.H.eigvalue", "T2.H.G0"),
    "T2.gain": ("T2.dw.eq3", "T2.dw.total", "T2.sgn1", "T2.sgn2", "T2.sgn3", "T2.H.gain"),
    "T2.Linf": ("T2.W", "T2.gain", "T2.H.solutions"),
    "T2.L2": ("T2.gain", "T2.connectivity"),
    "T2.collision": ("T2.Linf", "T2.H.defswarm"),
    "T2.connectivity": ("T2.Linf", "T2.H.defswarm", "T2.H.G0"),
    "T2.sumvdot": ("T2.H.defswarm",),
    "T2.W1.eq3": ("T2.sumvdot", "T2.W1.eq1"),
    "T2.Hequal": ("T2.H.premise",),
    "T2.W1.eq4": ("T2.W1.eq3", "T2.Hequal"),
    "T2.W1.total": ("T2.H.solutions",),
    "T2.sums": ("T2.W1.total", "T2.H.premise"),
    "T2.xvoptimal": ("T2.H.premise", "T2.H.as1", "T2.H.gradzero"),
    "T2.xvbound": ("T2.sums", "T2.xvoptimal"),
    "T2.consensus": ("T2.xvbound", "T2.L2", "T2.H.barbalat"),
    # proofs per law (verify.theory.proofs.laws; these ids exist only for a non-default law)
    "T1.A.Vdot": ("T1.Wdot.loop", "L.holder", "T1.H.solutions"),
    "T1.A.neg": ("T1.A.Vdot", "T1.H.gain"),
    "T1.A.bounded": ("T1.A.neg", "T1.W"),
    "T1.Wdot.bound.eps": ("T1.Wdot.loop", "L.smooth"),
    "T1.W.ub": ("T1.Wdot.bound.eps", "T1.H.gain", "T1.W"),
    "TW.sum": ("T1.rond", "TW.H.hessian"),
    "TW.W1dot": ("TW.sum", "TW.H.hessian", "T1.H.solutions"),
    "TW.xvbound": ("T1.W1.conv", "TW.H.hessian", "T1.H.gradzero"),
    # the estimator laws' theorem (verify.theory.proofs.estimator.PREMISES)
    **_ESTIMATOR_PREMISES,
}

#: theorem → ((conclusion, claim id), ...): the statements of Theorems theoremswarm and
#: theoremswarmdouble.
CONCLUSIONS = {
    "theoremswarm": (("centre tracks x*", "T1.xvbound"),
                     ("weighted centre tracks x*", "TW.xvbound"),
                     ("connectivity maintained", "T1.connectivity"),
                     ("collision avoidance", "T1.collision")),
    "theoremswarmdouble": (("centre tracks x*", "T2.xvbound"),
                           ("velocities track v*", "T2.consensus"),
                           ("connectivity maintained", "T2.connectivity"),
                           ("collision avoidance", "T2.collision")),
    "estimator": _ESTIMATOR_CONCLUSIONS,
}


@dataclass(frozen=True)
class Status:
    """The conclusion's status of one claim for the spec."""

    level: str
    reason: str
    chain: tuple[str, ...] = ()         # every claim the status rests on (transitively)
    assumes: tuple[str, ...] = ()       # assumed claims in the chain
    corrections: tuple[str, ...] = ()   # refuted-and-corrected claims in the chain
    weakest: tuple[str, ...] = ()       # the claims that set the level

    def to_dict(self) -> dict:
        return {"status": self.level, "reason": self.reason, "chain": list(self.chain),
                "assumes": list(self.assumes), "corrections": list(self.corrections),
                "weakest": list(self.weakest)}


@dataclass(frozen=True)
class Conclusion:
    theorem: str
    name: str
    claim: str
    status: Status
    steps: tuple = field(default=())    # (id, step, verdict text, status level) of the chain

    def to_dict(self) -> dict:
        return {"theorem": self.theorem, "conclusion": self.name, "claim": self.claim,
                **self.status.to_dict(),
                "steps": [{"id": i, "step": s, "verdict": v, "status": st}
                          for i, s, v, st in self.steps]}

    def to_text(self) -> str:
        st = self.status
        lines = [f"  {self.name}: {st.level.upper()} — {st.reason}"]
        if st.assumes:
            lines.append(f"      assuming: {', '.join(st.assumes)}")
        if st.corrections:
            lines.append(f"      with corrections of: {', '.join(st.corrections)}")
        lines.append("      chain: " + "; ".join(f"{i} [{v} → {s}]" for i, _, v, s in self.steps))
        return "\n".join(lines)


def _own(c) -> tuple[str, str]:
    v = c.verdict
    if v == PROVED:
        return HOLDS, "proved"
    if v == ASSUMED:
        return HOLDS, "assumed"
    if v == CHECKED:
        return CHECKED_ONLY, f"checked for {c.scope} only" if c.scope else "bounded instances only"
    if v == NUMERICAL:
        return NUMERIC, "numerical evidence only (sampled, not proved)"
    if v == REFUTED:
        k = c.correction
        if k is not None and k.complete:
            return CORRECTED, f"refuted as printed; holds with the correction: {k.change}"
        return FAILS, "refuted" + (f" ({c.reading})" if c.reading else "")
    if v == NOT_APPLICABLE:
        return NA, "not applicable to this spec"
    return OPEN, "not established: " + _short(c.evidence.replace("not established: ", ""), 100)


def premises_of(claims) -> dict[str, tuple[str, ...]]:
    ids = {c.id for c in claims}
    pre: dict[str, list[str]] = {c.id: [p for p in PREMISES.get(c.id, ()) if p in ids]
                                 for c in claims}
    for c in claims:
        for d in c.downstream:
            # hypotheses (*.H.*) are checked on the spec itself: a Remark listing one as
            # downstream explains it, the hypothesis does not rest on the Remark
            if d in pre and c.id not in pre[d] and ".H." not in d:
                pre[d].append(c.id)
    return {k: tuple(v) for k, v in pre.items()}


def propagate(claims) -> tuple:
    """The claims with ``status`` set (see the module docstring for the rule)."""
    by_id = {c.id: c for c in claims}
    pre = premises_of(claims)
    memo: dict[str, Status] = {}
    active: set[str] = set()

    def status(cid: str) -> Status:
        if cid in memo:
            return memo[cid]
        if cid in active:
            return Status(OPEN, f"circular dependency through {cid}")
        active.add(cid)
        c = by_id[cid]
        level, why = _own(c)
        chain, assumes, corr = [], [], []
        if c.verdict == ASSUMED:
            assumes.append(cid)
        if level == CORRECTED:
            corr.append(cid)
        weakest = [cid] if level != HOLDS else []
        bad = []
        for p in pre.get(cid, ()):
            s = status(p)
            chain += [p] + [x for x in s.chain if x not in chain]
            assumes += [x for x in s.assumes if x not in assumes]
            corr += [x for x in s.corrections if x not in corr]
            if s.level in (FAILS, NA, OPEN):
                bad.append((p, s))
            elif _RANK[s.level] > _RANK[level] and level not in (FAILS, NA, OPEN):
                level, weakest = s.level, list(s.weakest)
                why = f"rests on {', '.join(s.weakest) or p} ({s.level})"
            elif s.level == level and level != HOLDS:
                weakest += [w for w in s.weakest if w not in weakest]
        if bad and level not in (FAILS, NA):
            level = OPEN
            roots = []
            for p, s in bad:
                for r in (s.weakest if s.level == OPEN and s.weakest and s.weakest != (p,)
                          else (p,)):
                    if r not in roots:
                        roots.append(r)
            weakest = roots
            why = "rests on " + "; ".join(
                f"{r} ({_own(by_id[r])[0]}: {_short(_own(by_id[r])[1], 90)})"
                for r in roots if r in by_id)
        chain = list(dict.fromkeys(chain))
        if level == HOLDS:
            why = why + ("; every premise holds" if pre.get(cid) else "")
        st = Status(level, why, tuple(chain), tuple(assumes), tuple(corr), tuple(weakest))
        active.discard(cid)
        memo[cid] = st
        return st

    out = []
    for c in claims:
        st = status(c.id)
        extra = {}
        if c.verdict == REFUTED and c.standing is None and c.counterexample is not None \
                and c.counterexample.source != "generic":
            extra["standing"] = _standing(by_id, c)
        out.append(replace(c, status=st, **extra))
    return tuple(out)


def _standing(by_id, c) -> bool | None:
    """A spec counterexample meets the standing assumptions iff the spec does."""
    pref = c.id.split(".")[0]
    if pref not in ("T1", "T2"):
        return None
    hyps = [by_id.get(f"{pref}.H.{k}") for k in ("as1", "premise", "defswarm")]
    if any(h is None for h in hyps):
        return None
    if all(h.verdict in (PROVED, CHECKED, NUMERICAL, ASSUMED) for h in hyps):
        return True
    if any(h.verdict in (REFUTED, NOT_APPLICABLE) for h in hyps):
        return False
    return None


def _short(s: str, n: int = 140) -> str:
    s = " ".join(s.split())
    return s if len(s) <= n else s[: n - 1] + "…"


def conclusions(claims) -> tuple[Conclusion, ...]:
    """The theorem's conclusions present in ``claims`` (propagated first if needed)."""
    if any(c.status is None for c in claims):
        claims = propagate(claims)
    by_id = {c.id: c for c in claims}
    out = []
    for thm, items in CONCLUSIONS.items():
        for name, cid in items:
            c = by_id.get(cid)
            if c is None:
                continue
            st = c.status
            steps = tuple((i, by_id[i].step, by_id[i].verdict_text, by_id[i].status.level)
                          for i in (cid, *st.chain) if i in by_id)
            out.append(Conclusion(thm, name, cid, st, steps))
    return tuple(out)
