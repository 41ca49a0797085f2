"""Bounded symbolic work in the proof checker: how the checks use :mod:`symbolic.guard`
(docs/design.md, "Bounded symbolic work").

Two kinds of guarded calls:

* **cosmetic or canonicalising** work (an ``expand`` that only puts a side in a
  canonical form, a ``simplify`` of a value shown in the evidence, an ``nsimplify`` of a
  number): on overrun of the call's own limits the unsimplified value is used
  (:func:`keep`, :func:`attempt`) — every such step is an identity, so the comparison
  that follows stays sound, it may only fail to reduce (and then falls back to
  sampling, reported "numerical", or "not established").
* **decisions** ("does lhs − rhs reduce to 0"): a guarded call that does not finish
  decides nothing — the caller either treats it as "not reduced" (the cheaper sound
  method follows) or lets :class:`symbolic.guard.Undecided` reach the step's runner
  (:func:`verify.theory.proofs.checks.run_check`), which reports the step "not
  established (budget: ...)" / "not established (size: ...)" (:func:`stopped_text`).

Once the command's budget (:func:`symbolic.guard.budget`, ``tvswarm check --budget``) is
exhausted no fallback is taken: :class:`~symbolic.guard.Undecided` stops the step, so
work past the budget ends at the next guarded call.
"""

from __future__ import annotations

import math

from symbolic import guard

#: the reason of an Unknown stopped by the command's budget (symbolic.guard)
BUDGET_REASON = "command budget exhausted"
#: a step's own deadline: none (the command's budget still holds)
NO_DEADLINE = math.inf


def stop_if_exhausted(unknown: guard.Unknown) -> None:
    """Raise :class:`~symbolic.guard.Undecided` when ``unknown`` was stopped by the
    command's budget (or the budget is exhausted by now)."""
    if unknown.reason == BUDGET_REASON or guard.exhausted():
        raise guard.Undecided(unknown)


def keep(value):
    """A ``fallback=`` for the :mod:`symbolic.guard` wrappers: ``value`` (e.g. the
    unsimplified expression) when the call overran its own deadline or size limit;
    :class:`~symbolic.guard.Undecided` once the command's budget is exhausted."""
    def fallback(unknown):
        stop_if_exhausted(unknown)
        return value
    return fallback


def attempt(op, e, *args, **kwargs):
    """``(op(e, ...), True)``, or ``(e, False)`` when the guarded call ``op`` (e.g.
    ``guard.expand``) overran its own limits — so a memo can skip the kept value;
    :class:`~symbolic.guard.Undecided` once the command's budget is exhausted."""
    box = []

    def fallback(unknown):
        stop_if_exhausted(unknown)
        box.append(unknown)
        return e
    value = op(e, *args, fallback=fallback, **kwargs)
    return value, not box


def stopped_text(unknown: guard.Unknown, when: str = "") -> str:
    """"not established (size: ...)" for a size refusal, else "not established
    (budget: ...)", naming the call that stopped and ``when``."""
    reason = unknown.reason
    where = f"; stopped in {unknown.op}" if unknown.op else ""
    where += f" {when}" if when else ""
    if reason.startswith("size"):
        return f"not established ({reason}{where})"
    return f"not established (budget: {reason}{where})"


def run_bounded(fn, *args, op: str, **kwargs):
    """``fn(*args, **kwargs)`` under :func:`symbolic.guard.guarded` with no deadline of
    its own (the command's budget, the size and memory limits hold): its value or an
    :class:`~symbolic.guard.Unknown`; a memory or size overrun clears the proof memos
    (:func:`clear_memos`) so the process gets its memory back."""
    value = guard.guarded(fn, *args, op=op, seconds=NO_DEADLINE, max_nodes=None, **kwargs)
    if isinstance(value, guard.Unknown) and not value.reason.startswith(
            ("deadline", BUDGET_REASON)):
        clear_memos()
    return value


def clear_memos() -> None:
    """Drop the memoised polynomial views and canonical forms (:mod:`.fast`,
    :mod:`.canon`): after a step stopped for size or memory they may hold most of the
    process' memory.  Only a cache: every entry is recomputed on demand."""
    from . import canon, fast
    fast.clear_memos()
    canon.clear_memos()


def rational(x):
    """``nsimplify(x, rational=True)`` (a spec's float as the rational it is written as,
    e.g. 0.05 → 1/20), guarded; its fallback is the same reading by hand (the shortest
    decimal of the float), so counterexamples rebuild the same value — an exact answer,
    so it is used past the command's budget too (the law's variant is built outside any
    step)."""
    import sympy as sp

    def fallback(unknown):
        return sp.Rational(repr(float(x))) if not isinstance(x, sp.Basic) or x.is_Float \
            else sp.sympify(x)
    return guard.nsimplify(x, rational=True, fallback=fallback)
