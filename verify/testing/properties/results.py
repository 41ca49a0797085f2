"""The outcome of a property on a run (:class:`PropertyResult`), the registry of the
properties (:func:`prop`) and helpers the property modules share."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from symbolic.reporting import TextAsMarkdown

from .closed_loop import ClosedLoopRun


@dataclass(frozen=True)
class PropertyResult(TextAsMarkdown):
    """Outcome of one property on one run.  ``value`` is the measured quantity at
    its worst record (time ``worst_t``), ``bound`` what it was compared against."""

    name: str
    theorem: str
    holds: bool | None
    value: float
    bound: float
    detail: str
    worst_t: float | None = None
    premises: dict = field(default_factory=dict)

    def to_text(self) -> str:
        mark = {True: "holds", False: "FAILS", None: "n/a"}[self.holds]
        at = "" if self.worst_t is None else f" at t={self.worst_t:.6g}"
        return f"[{mark:>5}] {self.name}: {self.detail}{at}"

    def to_dict(self) -> dict:
        return {"name": self.name, "theorem": self.theorem, "holds": self.holds,
                "value": _num(self.value), "bound": _num(self.bound), "detail": self.detail,
                "worst_t": self.worst_t, "premises": self.premises}


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _thm(run: ClosedLoopRun) -> str:
    return "theoremswarm" if run.dynamics == "single" else "theoremswarmdouble"



def _steps(run: ClosedLoopRun):
    tr = run.trajectory
    n = run.n_valid
    h = np.diff(tr.t[:n])
    return tr, n, h


# --- the registry: every property says where it stands in a report and which runs it
# applies to; :func:`verify.testing.properties.suite.check_run` loops over it.

def always(run: ClosedLoopRun) -> bool:
    """The applicability of a property that every run has."""
    return True


_REGISTRY: dict[int, Callable[[ClosedLoopRun], PropertyResult]] = {}


def prop(*, rank: int, applies: Callable[[ClosedLoopRun], bool] = always):
    """Register a property function of a run: ``rank`` is its place in a report (unique),
    ``applies(run)`` says whether the property is checked on ``run`` at all.  The
    function is returned as it is, with ``applies`` as an attribute."""
    def register(fn):
        held = _REGISTRY.get(rank)
        if held is not None and (held.__module__, held.__qualname__) != (fn.__module__,
                                                                           fn.__qualname__):
            raise ValueError(f"property rank {rank}: {fn.__name__} and "
                             f"{_REGISTRY[rank].__name__} both claim it")
        fn.applies = applies
        _REGISTRY[rank] = fn
        return fn
    return register


def registered() -> tuple[Callable[[ClosedLoopRun], PropertyResult], ...]:
    """Every property registered with :func:`prop` so far, in report order."""
    return tuple(fn for _, fn in sorted(_REGISTRY.items()))
