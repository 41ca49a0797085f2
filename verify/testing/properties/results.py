"""The outcome of a property on a run (:class:`PropertyResult`) and helpers the
property modules share."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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
