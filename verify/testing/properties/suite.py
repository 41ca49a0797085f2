"""Every property of a run, in report order."""

from __future__ import annotations

# each module registers its properties with results.prop (rank and applicability)
from . import consensus, safety, tracking  # noqa: F401
from .closed_loop import ClosedLoopRun
from .results import PropertyResult, always, registered

#: every property, in report order
PROPERTIES = registered()


def check_run(run: ClosedLoopRun, properties=PROPERTIES) -> list[PropertyResult]:
    """All applicable properties of one run (each property's ``applies``, given by
    :func:`~verify.testing.properties.results.prop`; velocity consensus only for double)."""
    return [p(run) for p in properties if getattr(p, "applies", always)(run)]
