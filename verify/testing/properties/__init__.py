"""The theorems' conclusions as property functions on closed-loop runs of the
generated, compiled controllers (issue 6).

A closed-loop run (:func:`run_case`, a :class:`ClosedLoopRun`) is one simulation of a
spec in the C harness (`verify.sim.harness`), recording every step (``record_every =
1``), so that every tolerance below can be derived per step from the step size h = dt.
Controllers are generated and compiled once per (costs, gains, N, R, d, backend) by a
:class:`BuildCache`; initial states, horizons and integrators need no rebuild.

Each property function takes a :class:`ClosedLoopRun` and returns a
:class:`PropertyResult` (``holds`` True / False, or None when it does not apply or
cannot be decided), with the premises of the theorem as observed on the run.  The
theorems are stated for continuous time; each property says how its discrete
tolerance is derived.

Theorem theoremswarm (single integrator, Eq. usingleswarm) and Theorem
theoremswarmdouble (double integrator, Eq. uswarm) share the hypotheses: G(0)
connected (the harness refuses a disconnected start), Assumption as1, ∇f_i = σx_i +
g_i(t) with one σ, and a gain condition (single β >= ‖φ_i‖₁ ∀i, t; double
β >= ‖(Π⊗I_m)Φ‖₂/√λ₂(L)).  Their conclusions: no collision, connectivity maintained,
the centre (1/N)Σx_i tracks x*(t) (double: and the velocities reach consensus on
v*(t)).  The first two are proved from the first Lyapunov function W only, so they
are claimed (and tested) also outside the class of costs.

Findings: a property that fails on a run is a finding; :data:`FINDINGS` lists them
(with the shrunk case and a command that reproduces it).  ``python -m
verify.testing.properties KEY`` re-runs one.

Modules: :mod:`.build` (the build cache), :mod:`.closed_loop` (runs),
:mod:`.results`, :mod:`.safety` (collision, connectivity, gain condition, W),
:mod:`.tracking` (the centre tracks x*), :mod:`.consensus` (velocity consensus),
:mod:`.suite` (all of them), :mod:`.laws` (a drawn case under a ``[law]`` and the law's
centre invariant), :mod:`.findings` (the catalogue, data in ``findings/``).
This module re-exports their public names.
"""

from .build import BuildCache, Controller, class_form, controller_key, default_cache
from .closed_loop import MAX_STEP_RATIO, ROUNDOFF, ClosedLoopRun, PairTerms, run_case
from .consensus import velocity_consensus
from .laws import INVARIANT_TOL, centre_invariant, with_law
from .findings import FINDINGS, FINDINGS_BY_KEY, Finding, load_findings, reproduce_finding
from .results import PropertyResult
from .safety import (collision_avoidance, connectivity_maintained, gain_condition_along_run,
                     lyapunov_nonincreasing)
from .suite import PROPERTIES, check_run
from .tracking import REFINE, center_tracks_optimum, center_tracks_optimum_as_h_to_0

__all__ = [
    "BuildCache", "Controller", "class_form", "controller_key", "default_cache",
    "MAX_STEP_RATIO", "ROUNDOFF", "ClosedLoopRun", "PairTerms", "run_case",
    "PropertyResult", "collision_avoidance", "connectivity_maintained",
    "gain_condition_along_run", "lyapunov_nonincreasing", "center_tracks_optimum",
    "center_tracks_optimum_as_h_to_0", "REFINE", "velocity_consensus", "PROPERTIES",
    "check_run", "FINDINGS", "FINDINGS_BY_KEY", "Finding", "load_findings",
    "reproduce_finding", "centre_invariant", "with_law", "INVARIANT_TOL",
]
