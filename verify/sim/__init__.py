"""Simulation: the closed loop in C (:mod:`verify.sim.harness`: sim.c, its build and
ctypes loader), initial states (:mod:`~verify.sim.initial`), the :class:`Trajectory`
records (:mod:`~verify.sim.trajectory`), the independent NumPy reference
(:mod:`~verify.sim.reference`, driven by :class:`symbolic.numeric.NumericTerms`), x*(t)
(:mod:`~verify.sim.xstar`), metrics (:mod:`~verify.sim.metrics`) and one spec end to end
(:mod:`~verify.sim.pipeline`).

Public names (imported on first use): :func:`simulate` (a spec → its
:class:`Trajectory`), :func:`run_spec` (a spec → a :class:`RunResult` with metrics),
:class:`Trajectory`, :func:`write_trajectory`, :class:`UndefinedControllerError`."""

from __future__ import annotations

import importlib

_HOME = {"simulate": ("pipeline", "simulate_spec"), "run_spec": ("pipeline", "run_spec"),
         "RunResult": ("pipeline", "RunResult"),
         "UndefinedControllerError": ("pipeline", "UndefinedControllerError"),
         "Trajectory": ("trajectory", "Trajectory"),
         "write_trajectory": ("trajectory", "write_trajectory")}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'verify.sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home[0]}"), home[1])
    globals()[name] = value
    return value
