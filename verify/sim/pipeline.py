"""One spec end to end: derive → generate C → compile the harness → simulate in C →
metrics (``metrics.json``).  Figures are drawn by the report layer
(:func:`verify.report.plots.plot_result`).  Used by ``tvswarm simulate``, ``tvswarm
paper`` and ``tvswarm check``.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

from symbolic.assumptions import AssumptionReport, check_assumptions
from symbolic.derive import Derivation, derive
from symbolic.spec import Problem
from verify.sim.harness.build import build_harness
from verify.sim.harness.loader import law_defines, load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.metrics import Metrics, compute_metrics
from verify.sim.trajectory import Trajectory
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


def generate_and_build(der: Derivation, out: Path, backend: str = "sympy") -> Path:
    """Write the generated controller to ``out/c`` and compile it with the harness."""
    from codegen.emit import generate
    gen_dir = out / "c"
    generate(der, gen_dir, backend=backend)
    return build_harness(gen_dir, der.problem.name, out / "build",
                         defines=law_defines(der.problem))


def run_spec(problem: Problem, out: Path, *, backend: str = "sympy", label: str | None = None,
             log=print, der: Derivation | None = None) -> RunResult:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    label = label or problem.name
    log(f"[{label}] deriving terms for {problem.N} agents ...")
    der = der or derive(problem)
    assumptions = check_assumptions(der)
    log(f"[{label}] generating C ({backend}) and compiling the harness ...")
    so = generate_and_build(der, out, backend)
    lib = load_harness(so, problem.name)
    x0, v0 = initial_state(problem)
    sim = problem.simulation
    steps = int(round(sim.t_end / sim.dt))
    log(f"[{label}] simulating {steps} steps of {problem.N} agents in C "
        f"(t_end = {sim.t_end:g}, dt = {sim.dt:g}, {sim.integrator}) ...")
    traj = simulate(lib, x0, v0 if problem.dynamics == "double" else None, sim.t_end, sim.dt,
                    sim.record_every, sim.integrator, progress=sys.stderr.isatty())
    log(f"[{label}] {traj.message} ({traj.wall_seconds:.2f} s)")
    opt = optimal_trajectory(der, assumptions, traj.t)
    metrics = compute_metrics(der, traj, opt)
    (out / "metrics.json").write_text(json.dumps(metrics.to_dict(), indent=1))
    return RunResult(problem, der, assumptions, traj, opt, metrics, out)


def stderr_log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
