"""One spec end to end: derive → generate C → compile the harness → simulate in C →
metrics (``metrics.json``) and the recorded trajectory (``trajectory.npz``,
``trajectory.csv``; :func:`verify.sim.trajectory.write_trajectory`).  Figures are drawn
by the report layer (:func:`verify.report.plots.plot_result`).  Used by ``tvswarm
simulate``, ``tvswarm paper`` and ``tvswarm check``.

A spec whose φ_i is undefined (ERROR diagnoses of :mod:`symbolic.diagnostics`: a
non-convex cost, a singular or non-finite Hessian, g_i(t) with a pole on the horizon, or
a state name no cost uses) is refused (:class:`UndefinedControllerError`, exit 2 on the
command line): by the cheap Hessian diagnoses before anything is generated, or by the
assumption checks, which run while the C compiles (``run_spec``), with the generated files
removed again.
"""

from __future__ import annotations

import json
import sys
import threading
from dataclasses import dataclass, field, replace
from pathlib import Path

from symbolic import guard
from symbolic.assumptions import (AssumptionReport, cached_assumptions, check_assumptions,
                                  skipped_report)
from symbolic.derive import Derivation, derive
from symbolic.spec import Problem
from verify.sim.harness.build import float_defines, start_build
from verify.sim.harness.loader import law_defines, load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.metrics import Metrics, compute_metrics
from verify.sim.trajectory import Trajectory, write_trajectory
from verify.sim.xstar import OptimalTrajectory, optimal_trajectory


@dataclass(frozen=True)
class RunResult:
    problem: Problem
    derivation: Derivation
    assumptions: AssumptionReport
    trajectory: Trajectory
    optimal: OptimalTrajectory
    metrics: Metrics
    out: Path
    figures: dict = field(default_factory=dict)   # name -> PNG path, set by the report layer
    plot_notes: tuple[str, ...] = ()               # what the figures leave out, and why


#: diagnosis codes (symbolic.diagnostics) that leave φ_i undefined somewhere in the region
UNDEFINED_CODES = ("nonconvex", "not-strongly-convex", "singular-hessian", "hessian-not-finite",
                   "g-unbounded")


class UndefinedControllerError(ValueError):
    """φ_i is undefined for this spec: simulating it would only produce inf/NaN."""


def unused_state(problem: Problem) -> tuple[str, ...]:
    """State names that no agent's cost uses (H_i then has a zero row: singular)."""
    used = set().union(*(c.names for c in problem.costs))
    return tuple(s for s in problem.state if s not in used)


def refuse_undefined(der: Derivation, assumptions: AssumptionReport | None = None) -> None:
    """Raise :class:`UndefinedControllerError` with the diagnosis when φ_i is undefined.

    Cheap: the unused state names and the Hessian diagnoses (or, when ``assumptions`` are
    given, their ERROR diagnoses, which also cover g_i(t) on the horizon)."""
    p = der.problem
    unused = unused_state(p)
    if unused:
        names = ", ".join(unused)
        raise UndefinedControllerError(
            f"state: {names} {'is' if len(unused) == 1 else 'are'} used by no cost, so H_i is "
            f"singular and phi_i = -H_i^-1(...) is undefined; drop {names} from state or use "
            f"{'it' if len(unused) == 1 else 'them'} in a cost")
    if assumptions is not None:
        diags = assumptions.diagnoses
    else:
        from symbolic.diagnostics import hessian_diagnoses
        diags = hessian_diagnoses(der)
    bad = [d for d in diags if d.severity == "error" and d.code in UNDEFINED_CODES]
    if bad:
        more = f" (and {len(bad) - 1} more diagnoses: tvswarm derive lists them)" if len(bad) > 1 else ""
        raise UndefinedControllerError(
            f"{bad[0].message}{more}; not run: phi_i needs a strongly convex cost whose "
            f"H_i is finite and invertible on the region")


class PairSpacingError(ValueError):
    """The compiled C has one spacing d, the spec gives per-pair d_ij."""


def require_pair_spacing(lib, problem: Problem) -> None:
    """Raise :class:`PairSpacingError` when ``problem`` has per-pair spacings d_ij (a
    ``[swarm] spacing`` table or ``formation``) but the harness ``lib`` has d compiled in
    (no ``NAME_params_default``: the run-time parameters of issue 13, which carry the
    d_ij table), so the C would silently fly every pair at the smallest d_ij."""
    if problem.swarm.uniform or hasattr(lib.lib, f"{problem.name}_params_default"):
        return
    raise PairSpacingError(
        f"swarm.{'formation' if problem.swarm.formation is not None else 'spacing'}: per-pair "
        f"spacings d_ij need the run-time parameters of the generated C (NAME_params), and "
        f"this build compiles one d = {problem.swarm.d:g} into the controller; not run (the "
        f"NumPy reference verify.sim.pair_terms.simulate_pairs_reference runs d_ij)")


def theorem_warnings(assumptions: AssumptionReport) -> tuple[str, ...]:
    """One line per theorem whose premises on the costs fail (running is legitimate
    exploration, but the theorem does not apply)."""
    return tuple(f"Theorem {thm} does not apply: " + "; ".join(reasons)
                 for thm, (ok, reasons) in assumptions.applies.items() if not ok)


def with_overrides(problem: Problem, *, t_end=None, dt=None, integrator=None,
                   record_every=None) -> Problem:
    """The problem with simulation settings replaced (command-line overrides)."""
    sim = problem.simulation
    new = replace(sim,
                  t_end=sim.t_end if t_end is None else float(t_end),
                  dt=sim.dt if dt is None else float(dt),
                  integrator=sim.integrator if integrator is None else integrator)
    if record_every is None and (t_end is not None or dt is not None):
        record_every = max(1, int(round(new.t_end / new.dt / 2000)))
    if record_every is not None:
        new = replace(new, record_every=int(record_every))
    return replace(problem, simulation=new)


def start_generate_and_build(der: Derivation, out: Path, backend: str = "sympy",
                             scalar: str = "double"):
    """Write the generated controller (C type ``scalar``) to ``out/c`` and start compiling
    it with the harness (a float controller behind sim.c's double boundary,
    ``harness/float_shim.h``): a :class:`~verify.sim.harness.build.HarnessBuild` whose
    ``result()`` is the library.  Returns (build, paths written)."""
    from codegen.emit import generate
    gen_dir = out / "c"
    paths = generate(der, gen_dir, backend=backend, scalar=scalar)
    build = start_build(gen_dir, der.problem.name, out / "build",
                        defines=law_defines(der.problem)
                        + (float_defines(der.problem.name) if scalar == "float" else ()))
    return build, paths


def generate_and_build(der: Derivation, out: Path, backend: str = "sympy",
                       scalar: str = "double") -> Path:
    """:func:`start_generate_and_build` and wait: the path of the compiled library."""
    build, _ = start_generate_and_build(der, out, backend, scalar)
    with build:
        return build.result()


def run_spec(problem: Problem, out: Path, *, backend: str = "sympy", label: str | None = None,
             log=print, der: Derivation | None = None, allow_undefined: bool = False,
             write_files: bool = True, assumptions: AssumptionReport | None = None,
             checks: bool = True, scalar: str = "double",
             checks_budget: float | None = None) -> RunResult:
    """Simulate ``problem`` in C; write ``out/metrics.json`` and ``out/trajectory.npz`` /
    ``.csv`` (unless ``write_files`` is False).  Refuses a spec whose φ_i is undefined
    (:func:`refuse_undefined`) unless ``allow_undefined``.

    ``assumptions``: the report of :func:`check_assumptions` for ``der`` if the caller has
    it (else computed, or taken from the cache of :mod:`symbolic.check_cache`);
    ``checks=False`` (``--no-checks``): no assumption verdicts at all
    (:func:`symbolic.assumptions.skipped_report`; only the cheap Hessian diagnoses guard
    the run).  ``scalar="float"``: the controller in the loop is the single-precision
    C (``--scalar float``); plant, integrator and metrics stay double.
    ``checks_budget`` (seconds, ``tvswarm simulate --budget``): the wall of the
    assumption checks (:func:`symbolic.guard.budget`); what they did not finish is "not
    established (budget)" and the run goes ahead without waiting for it."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    label = label or problem.name
    log(f"[{label}] deriving terms for {problem.N} agents ...")
    der = der or derive(problem)
    if checks and assumptions is None:
        assumptions = cached_assumptions(der)     # computed before: no recomputation
    if not allow_undefined and (assumptions is None or assumptions.skipped or not checks):
        refuse_undefined(der)                     # cheap, before the assumption checks
    if not checks:
        assumptions = skipped_report(der)
        log(f"[{label}] assumption checks skipped (--no-checks): no verdicts computed")
    generating = (f"generating C ({backend}{', float' if scalar == 'float' else ''}) and "
                  f"compiling the harness")
    if assumptions is None:
        # the C compiles (in compiler processes) and then runs while the checks run in a
        # thread beside it: the run never waits on a check.  A spec the checks refuse
        # leaves no generated file behind and writes no run.
        log(f"[{label}] {generating} while the assumptions are checked ...")
        build, paths = start_generate_and_build(der, out, backend, scalar)
        checks_job = _Checks(der, checks_budget)
        so = None
        try:
            with build:                           # stops the compiles on any exception
                so = build.result()
            traj = _run(problem, so, label, log)
            assumptions = checks_job.result()
            if not allow_undefined:
                refuse_undefined(der, assumptions)    # also g_i(t) on the horizon
        except BaseException:
            checks_job.wait()                     # within its budget; its answer is moot
            _remove([*paths, *([so] if so is not None else [])])
            raise
        _warn(assumptions, label, log)
    else:
        if not allow_undefined and not assumptions.skipped:
            refuse_undefined(der, assumptions)    # also g_i(t) on the horizon
        _warn(assumptions, label, log)
        log(f"[{label}] {generating} ...")
        traj = _run(problem, generate_and_build(der, out, backend, scalar), label, log)
    opt = optimal_trajectory(der, assumptions, traj.t)
    metrics = compute_metrics(der, traj, opt)
    if write_files:
        (out / "metrics.json").write_text(json.dumps(metrics.to_dict(), indent=1))
        write_trajectory(out, traj, problem.state, opt)
    return RunResult(problem, der, assumptions, traj, opt, metrics, out)


def _run(problem: Problem, so: Path, label: str, log) -> Trajectory:
    """Load the compiled harness ``so`` and simulate ``problem`` from its start."""
    lib = load_harness(so, problem.name)
    require_pair_spacing(lib, problem)
    x0, v0 = initial_state(problem)
    sim = problem.simulation
    steps = int(round(sim.t_end / sim.dt))
    log(f"[{label}] simulating {steps} steps of {problem.N} agents in C "
        f"(t_end = {sim.t_end:g}, dt = {sim.dt:g}, {sim.integrator}) ...")
    traj = simulate(lib, x0, v0 if problem.dynamics == "double" else None, sim.t_end, sim.dt,
                    sim.record_every, sim.integrator, progress=sys.stderr.isatty())
    log(f"[{label}] {traj.message} ({traj.wall_seconds:.2f} s)")
    return traj


class _Checks:
    """:func:`check_assumptions` of ``der`` in a thread of its own, within ``budget``
    seconds (:func:`symbolic.guard.budget`) and any enclosing command budget, started at
    once (a caller's :func:`symbolic.guard.exempt` is for the run, not for its checks).
    :meth:`result` waits for it (its exception is raised there)."""

    def __init__(self, der: Derivation, budget: float | None):
        self._box: dict = {}

        def work():
            try:
                with guard.budget(budget):
                    self._box["rep"] = check_assumptions(der)
            except BaseException as exc:          # noqa: BLE001 - re-raised in result()
                self._box["exc"] = exc
        self._thread = threading.Thread(target=work, name="tvswarm-checks", daemon=True)
        self._thread.start()

    def result(self) -> AssumptionReport:
        self._thread.join()
        if "exc" in self._box:
            raise self._box["exc"]
        return self._box["rep"]

    def wait(self) -> None:
        """Wait for the thread and drop its answer (the command failed): its budget,
        which holds process-wide, ends with it."""
        self._thread.join()


def _warn(assumptions: AssumptionReport, label: str, log) -> None:
    for w in theorem_warnings(assumptions):
        log(f"[{label}] warning: {w}")
    for note in assumptions.notes:   # [parameters]: the checks and x* use the spec's values
        log(f"[{label}] note: {note}")


def _remove(paths) -> None:
    """Delete the files ``generate`` wrote (and their folder if that leaves it empty)."""
    for f in map(Path, paths):
        f.unlink(missing_ok=True)
    for d in {Path(f).parent for f in paths}:
        try:
            d.rmdir()
        except OSError:
            pass


def stderr_log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def simulate_spec(spec, out=None, *, t_end=None, dt=None, integrator=None,
                  backend: str = "sympy", log=None) -> Trajectory:
    """The Python entry point: simulate ``spec`` (a path to a TOML spec, a
    :class:`~symbolic.spec.Problem` or a :class:`~symbolic.derive.Derivation`) in C and
    return its :class:`~verify.sim.trajectory.Trajectory`.  With ``out`` the files of
    ``tvswarm simulate`` (without plots) are written there; otherwise the build happens in
    a temporary directory that is removed.  Raises :class:`UndefinedControllerError` for
    a spec whose φ_i is undefined."""
    import tempfile
    from symbolic.spec import load_spec
    der = spec if isinstance(spec, Derivation) else None
    problem = der.problem if der is not None else (spec if isinstance(spec, Problem)
                                                   else load_spec(spec))
    overridden = with_overrides(problem, t_end=t_end, dt=dt, integrator=integrator)
    if der is not None and overridden != problem:
        der = None     # derivation does not depend on the horizon, but keep it consistent
    log = log or (lambda msg: None)
    if out is not None:
        return run_spec(overridden, Path(out), backend=backend, log=log, der=der).trajectory
    with tempfile.TemporaryDirectory(prefix="tvswarm-") as tmp:
        return run_spec(overridden, Path(tmp), backend=backend, log=log, der=der,
                        write_files=False).trajectory
