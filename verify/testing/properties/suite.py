"""Every property of a run, in report order."""

from __future__ import annotations

from .closed_loop import ClosedLoopRun
from .consensus import velocity_consensus
from .results import PropertyResult
from .safety import (collision_avoidance, connectivity_maintained, gain_condition_along_run,
                     lyapunov_nonincreasing)
from .tracking import center_tracks_optimum


#: every property, in report order
PROPERTIES = (collision_avoidance, connectivity_maintained, gain_condition_along_run,
              lyapunov_nonincreasing, center_tracks_optimum, velocity_consensus)


def check_run(run: ClosedLoopRun, properties=PROPERTIES) -> list[PropertyResult]:
    """All applicable properties of one run (velocity consensus only for double)."""
    out = []
    for prop in properties:
        if prop is velocity_consensus and run.dynamics != "double":
            continue
        out.append(prop(run))
    return out
