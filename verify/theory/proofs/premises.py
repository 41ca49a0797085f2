"""Premises about the spec's potential that a certificate rests on
(:mod:`verify.theory.proofs.checks`): a certificate term holding a value of V_ij is ≥ 0
only by Definition defswarm's "nonnegative" (Eq. ``defswarm``); on a spec that premise
is decided for the spec's own potential before the certificate counts."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp
from sympy.core.function import AppliedUndef

from .symbols import base_and_order

#: the justification of a certificate term that is ≥ 0 because V_ij is (Definition
#: defswarm: "a differentiable nonnegative function"); a term holding a value of V_ij
#: (not only of its derivatives) rests on it whatever its stated justification
V_NONNEG = "V ≥ 0 (defswarm)"

SEARCH_TEXT = ("searched: the agents on a line, a regular polygon, a regular polygon with "
               "its centre and a triangular lattice at the spacings where V < 0, and random "
               "points")


@dataclass(frozen=True)
class PremiseCheck:
    """A premise of a certificate decided for the spec's potential: ``holds`` False
    (fails: ``witnesses`` are distances r with V(r) < 0 for the pairs the proof model
    evaluates, the spec's initial-pair potential), None (not decided)."""

    premise: str
    holds: bool | None
    text: str
    witnesses: tuple = ()

    def to_text(self) -> str:
        word = "fails" if self.holds is False else "is not decided"
        return (f"the certificate's premise {self.premise} {word} for the spec's potential: "
                f"{self.text}")


def _holds_V_value(term) -> bool:
    return isinstance(term, sp.Basic) and any(
        a.func.__name__.startswith("V") and base_and_order(a.func.__name__)[1] == 0
        for a in term.atoms(AppliedUndef))


def _check_V_nonneg(problem) -> PremiseCheck:
    """V ≥ 0 on (0, R) for both pair classes and every distinct d_ij
    (:func:`symbolic.defswarm.nonnegative`; beyond R a non-initial pair's V is its value
    at R, covered by continuity)."""
    from symbolic.defswarm import MAX_SPACINGS, nonnegative
    from symbolic.potential import potential_terms
    from symbolic.spacing import distinct
    ds = [None] if problem.swarm.pairs is None else list(distinct(problem.swarm.pairs))
    fails, undecided, witnesses = [], [], []
    if len(ds) > MAX_SPACINGS:
        undecided.append(f"{len(ds) - MAX_SPACINGS} distinct d_ij not checked (limit "
                         f"{MAX_SPACINGS} values)")
    for d in ds[:MAX_SPACINGS]:
        pt = potential_terms(problem, d)
        for pair, V, dV in (("initial", pt.V_initial, pt.dV_initial),
                            ("other", pt.V_other, pt.dV_other)):
            ok, method, detail, w = nonnegative(V, dV, pt.r, pt.R)
            where = f"{pair} pairs" + ("" if d is None else f" at d_ij = {d:g}")
            if ok is False:
                fails.append(f"{where}: {detail} ({method})")
                if w is not None and pair == "initial" and w not in witnesses:
                    witnesses.append(w)
            elif ok is None:
                undecided.append(f"{where}: {detail} ({method})")
    if fails:
        return PremiseCheck(V_NONNEG, False, "; ".join(fails + undecided), tuple(witnesses))
    if undecided:
        return PremiseCheck(V_NONNEG, None, "; ".join(undecided))
    return PremiseCheck(V_NONNEG, True, "V ≥ 0 on (0, R) for both pair classes (exact)")


#: premise → its decision for a spec's Problem (a premise about V(d) = 0, V' ... would be
#: registered here, its certificate terms naming it as their justification)
POTENTIAL_PREMISES: dict[str, Callable] = {V_NONNEG: _check_V_nonneg}


def _broken_premise(ctx, model, built: Built) -> PremiseCheck | None:
    """The first premise about the potential that ``built``'s certificate rests on and
    that does not hold (fails, or is not decided) for the spec's potential; None when
    every such premise holds, or on the generic model (its V_ij is undefined: the
    premise is the hypothesis defswarm itself, checked separately)."""
    if ctx.derivation is None or model.source == "generic":
        return None
    needed = []
    for term, why in built.certificate:
        key = why if why in POTENTIAL_PREMISES else V_NONNEG if _holds_V_value(term) else None
        if key is not None and key not in needed:
            needed.append(key)
    for key in needed:
        memo = ("potential premise", key)
        if memo not in ctx.results:
            ctx.results[memo] = POTENTIAL_PREMISES[key](ctx.derivation.problem)
        res = ctx.results[memo]
        if res.holds is not True:
            return res
    return None
