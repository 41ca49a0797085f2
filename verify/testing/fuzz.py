"""`tvswarm fuzz SPEC`: property-test one user spec in the C harness.

Hypothesis draws perturbations of the spec — a new random start (the spec's own rule,
another seed) or a jitter of its explicit positions, initial velocities (double
integrator), β and α scaled by small factors, a longer or shorter horizon — runs each
in the C harness (`verify.testing.properties.run_case`, every step recorded) and checks the
properties of `verify.testing.properties`: collision avoidance, connectivity, the gain
condition along the run (a premise, reported as such), W non-increasing, the centre
envelope (for the single integrator, where a failure at one step size may be the
step's, it is re-decided by step refinement) and velocity consensus (double).

Every choice shrinks towards "no perturbation", so a counterexample is reported as
close to the spec as possible.  For each property that failed, the shrunk case is
written as a complete spec (explicit positions, the perturbed gains compiled in) and
printed with the commands that reproduce it: ``tvswarm fuzz FILE --replay`` (the
properties of exactly that spec) and ``tvswarm simulate FILE --out DIR``.

β and α are changed at run time (``simulate(..., alpha=, beta=)``, no recompilation;
with Euler the harness assembles u exactly as NAME_control does); τ, costs, N, R and d
are not perturbed (they would need another controller).  Defaults: a 10 s horizon at
dt = 1e-3 (``--t-end``, ``--dt``), 10 examples, seed 0.

Exit codes: 0 no counterexample, 1 counterexamples found, 2 bad input.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DEFAULT_T_END = 10.0
DEFAULT_DT = 1e-3
DEFAULT_EXAMPLES = 10

BETA_FACTORS = (1.0, 0.9, 1.1, 0.75, 1.25, 0.5)
ALPHA_FACTORS = (1.0, 0.5, 2.0)
HORIZON_FACTORS = (1.0, 0.5, 1.5)
JITTERS = (0.0, 0.02, 0.1, 0.3)        # fraction of d, explicit positions only
VSCALES = (0.0, 0.1, 0.5)              # initial speed scale, double integrator


# ---------------------------------------------------------------------------
# one perturbation
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Perturbation:
    seed: int = 0
    jitter: float = 0.0
    vscale: float = 0.0
    beta_factor: float = 1.0
    alpha_factor: float = 1.0
    horizon_factor: float = 1.0

    def describe(self, spec_seed: int, explicit: bool) -> str:
        start = (f"positions jitter {self.jitter:g} d (seed {self.seed})" if explicit
                 else f"start seed {spec_seed + self.seed} (spec seed + {self.seed})")
        return (f"{start}, initial speed scale {self.vscale:g}, beta x{self.beta_factor:g}, "
                f"alpha x{self.alpha_factor:g}, horizon x{self.horizon_factor:g}")


@dataclass
class Outcome:
    perturbation: Perturbation
    text: str                       # the perturbed spec, gains compiled in
    results: dict = field(default_factory=dict)   # property name -> PropertyResult
    message: str = ""

    def failed(self) -> list[str]:
        return [k for k, r in self.results.items() if r.holds is False]


def perturbations(problem):
    """Hypothesis strategy of the perturbations that apply to ``problem`` (jitter only
    for explicit positions, initial speeds only for the double integrator); every
    choice lists "no change" first, so shrinking returns towards the spec (seed 0, no
    jitter, at rest, the spec's own β, α and horizon).  ``problem`` must be a
    :class:`symbolic.spec.Problem` (InvalidArgument where this is called otherwise)."""
    from hypothesis import strategies as st
    from symbolic.spec import Problem
    from verify.testing._validation import check_type
    check_type(Problem, problem, "problem")
    explicit = problem.simulation.positions is not None
    return st.builds(
        Perturbation,
        seed=st.integers(0, 2 ** 31 - 1),
        jitter=st.sampled_from(JITTERS) if explicit else st.just(0.0),
        vscale=st.sampled_from(VSCALES) if problem.dynamics == "double" else st.just(0.0),
        beta_factor=st.sampled_from(BETA_FACTORS),
        alpha_factor=st.sampled_from(ALPHA_FACTORS),
        horizon_factor=st.sampled_from(HORIZON_FACTORS),
    )


class Fuzzer:
    """Runs and memoises perturbations of one spec."""

    def __init__(self, text: str, t_end: float, dt: float, backend: str = "sympy",
                 limit: bool = True, log=None):
        from symbolic.spec import parse_spec
        self.base_text = text
        self.problem = parse_spec(text)        # validates (SpecError -> exit 2)
        self.t_end, self.dt = float(t_end), float(dt)
        self.backend = backend
        self.limit = limit
        self.log = log or (lambda msg: None)
        self.memo: dict[Perturbation, Outcome] = {}

    # the perturbed spec ----------------------------------------------------
    def spec_for(self, pz: Perturbation) -> str:
        """The perturbed spec as TOML (``symbolic.spec.dump_spec``): the spec's Problem
        with the perturbed gains and horizon, the step, and an explicit start."""
        from dataclasses import replace
        from symbolic.spec import default_record_every, dump_spec
        from verify.sim.initial import initial_state
        p = self.problem
        rng = np.random.default_rng(pz.seed)
        explicit = p.simulation.positions is not None
        if explicit:
            x0 = np.array(p.simulation.positions, float)
            if pz.jitter > 0:
                x0 = x0 + rng.uniform(-1, 1, x0.shape) * pz.jitter * p.swarm.d
        else:
            prob = replace(p, simulation=replace(p.simulation, seed=p.simulation.seed + pz.seed))
            x0, _ = initial_state(prob)
        velocities = None
        if p.dynamics == "double":
            v0 = (np.array(p.simulation.velocities, float) if p.simulation.velocities
                  else np.zeros_like(x0))
            if pz.vscale > 0:
                v0 = v0 + rng.uniform(-1, 1, v0.shape) * pz.vscale
            velocities = _rounded(v0)
        t_end = float(self.t_end * pz.horizon_factor)
        sim = replace(p.simulation, t_end=t_end, dt=self.dt, positions=_rounded(x0),
                      velocities=velocities, record_every=default_record_every(t_end, self.dt))
        gains = replace(p.gains, alpha=float(p.gains.alpha * pz.alpha_factor),
                        beta=float(p.gains.beta * pz.beta_factor))
        comments = [f"tvswarm fuzz: perturbation of {p.name} — "
                    + pz.describe(p.simulation.seed, explicit)]
        return dump_spec(replace(p, gains=gains, simulation=sim), comments=comments)

    # one run -----------------------------------------------------------------
    def outcome(self, pz: Perturbation) -> Outcome:
        from symbolic.spec import parse_spec
        from verify.testing import properties as P
        from symbolic.geometry import MIN_SEPARATION
        from verify.sim.initial import check_initial
        if pz in self.memo:
            return self.memo[pz]
        text = self.spec_for(pz)
        out = Outcome(pz, text)
        prob = parse_spec(text)
        why = check_initial(np.array(prob.simulation.positions), prob.swarm.R,
                            MIN_SEPARATION * prob.swarm.d)
        if why is not None:
            out.message = f"start rejected: {why}"
            self.memo[pz] = out
            return out
        # run with the spec's compiled controller and the perturbed gains at run time
        run = self._run(prob)
        out.message = run.trajectory.message
        for prop in P.check_run(run):
            out.results[prop.name] = prop
        c = out.results.get("center_tracks_optimum")
        if (self.limit and c is not None and c.holds is False and prob.dynamics == "single"):
            lim = P.center_tracks_optimum_as_h_to_0(self._base(prob), alpha=prob.gains.alpha,
                                                    beta=prob.gains.beta,
                                                    backend=self.backend)
            out.results["center_tracks_optimum_as_h_to_0"] = lim
            c = P.PropertyResult(c.name, c.theorem, None, c.value, c.bound,
                                 c.detail + " (at this h; see the refinement)", c.worst_t,
                                 c.premises)
            out.results["center_tracks_optimum"] = c
        out.results["step_resolution"] = P.PropertyResult(
            "step_resolution", "discretisation", run.resolved, run.step_ratio,
            P.MAX_STEP_RATIO, f"max step ratio |d(x_i - x_j)| / gap = {run.step_ratio:.3g} "
                              f"(<= {P.MAX_STEP_RATIO} resolves the closed loop)")
        self.memo[pz] = out
        return out

    def _base(self, prob):
        """``prob`` with the spec's own (compiled) gains."""
        from dataclasses import replace
        return replace(prob, gains=self.problem.gains)

    def _run(self, prob):
        """The base spec's controller with the perturbed gains given at run time: a β/α
        perturbation needs no recompilation."""
        from verify.testing import properties as P
        return P.run_case(self._base(prob), backend=self.backend, alpha=prob.gains.alpha,
                          beta=prob.gains.beta)


# ---------------------------------------------------------------------------
# the search
# ---------------------------------------------------------------------------


def _rounded(a) -> tuple[tuple[float, ...], ...]:
    """An N x m array rounded to 6 decimals (a readable counterexample spec)."""
    return tuple(tuple(round(float(c), 6) + 0.0 for c in row) for row in a)


def _exc(name: str):
    return type(f"Counterexample_{name}", (AssertionError,), {})


def fuzz(text: str, *, examples: int = DEFAULT_EXAMPLES, seed: int = 0,
         t_end: float = DEFAULT_T_END, dt: float = DEFAULT_DT, backend: str = "sympy",
         limit: bool = True, progress=None) -> tuple[Fuzzer, dict[str, Outcome]]:
    """Search, then shrink one counterexample per failing property.  Returns the
    fuzzer (with every outcome) and {property: shrunk outcome}."""
    from hypothesis import HealthCheck, Phase, Verbosity, given, settings
    from hypothesis import seed as hseed

    fz = Fuzzer(text, t_end, dt, backend, limit)
    say = progress or (lambda msg: None)
    common = dict(database=None, deadline=None, derandomize=False,
                  suppress_health_check=list(HealthCheck), verbosity=Verbosity.quiet)
    count = {"n": 0}
    explicit = fz.problem.simulation.positions is not None

    @hseed(seed)
    @settings(max_examples=max(1, examples), phases=[Phase.explicit, Phase.generate], **common)
    @given(pz=perturbations(fz.problem))
    def search(pz):
        seen = pz in fz.memo
        o = fz.outcome(pz)
        if seen:
            return
        count["n"] += 1
        bad = o.failed()
        say(f"[fuzz {count['n']}] {pz.describe(fz.problem.simulation.seed, explicit)}: "
            + (("FAILS " + ", ".join(bad)) if bad else (o.message or "ok")))

    from hypothesis import example
    search = example(pz=Perturbation())(search)
    if examples > 0:
        search()
    else:
        fz.outcome(Perturbation())
    failing = sorted({k for o in fz.memo.values() for k in o.failed()})
    shrunk: dict[str, Outcome] = {}
    for name in failing:
        o = _shrink(fz, name, seed, examples, common, say)
        if o is not None:
            shrunk[name] = o
    return fz, shrunk


def _shrink(fz: Fuzzer, name: str, seed: int, examples: int, common: dict, say):
    """Hypothesis search that fails only on property ``name``; the last failing call
    is the shrunk example (Hypothesis replays the minimal one last)."""
    from hypothesis import Phase, example, given, settings
    from hypothesis import seed as hseed
    err = _exc(name)
    last: dict = {}
    steps = {"n": 0}
    explicit = fz.problem.simulation.positions is not None

    @hseed(seed)
    @settings(max_examples=max(1, examples),
              phases=[Phase.explicit, Phase.generate, Phase.shrink], **common)
    @given(pz=perturbations(fz.problem))
    def target(pz):
        o = fz.outcome(pz)
        r = o.results.get(name)
        if r is not None and r.holds is False:
            last["o"] = o
            steps["n"] += 1
            if steps["n"] % 5 == 1:
                say(f"[shrink {name}] failing case {steps['n']}: "
                    f"{pz.describe(fz.problem.simulation.seed, explicit)}")
            raise err(name)

    try:
        example(pz=Perturbation())(target)()
    except err:
        pass
    return last.get("o")


def _write(out_dir: Path, name: str, k: int, prop: str, o: Outcome) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"counterexample-{k}-{prop}.toml"
    path.write_text(o.text)
    return path


def report(fz: Fuzzer, shrunk: dict[str, Outcome], out_dir: Path, stream=None) -> None:
    stream = stream or sys.stdout
    p = fz.problem
    n = len(fz.memo)
    print(f"\ntvswarm fuzz {p.name}: {n} runs ({p.dynamics} integrator, N = {p.N}, "
          f"t_end {fz.t_end:g} x horizon factor, dt {fz.dt:g})", file=stream)
    if not shrunk:
        print("no counterexample found", file=stream)
        return
    explicit = p.simulation.positions is not None
    for k, (prop, o) in enumerate(sorted(shrunk.items()), start=1):
        r = o.results[prop]
        path = _write(out_dir, p.name, k, prop, o)
        kind = ("premise of the theorem (the run does not test it)" if prop ==
                "gain_condition_along_run" else
                "discretisation (the time step does not resolve the closed loop)" if prop ==
                "step_resolution" else f"conclusion of Theorem {r.theorem}")
        print(f"\ncounterexample {k}: {prop} — {kind}", file=stream)
        print(f"  shrunk to: {o.perturbation.describe(p.simulation.seed, explicit)}", file=stream)
        print(f"  {r.to_text()}", file=stream)
        prem = {key: val for key, val in r.premises.items() if val is not True}
        if prem:
            print("  premises not met on this run: " + ", ".join(
                f"{key} ({val})" for key, val in prem.items()), file=stream)
        others = [q for q in o.failed() if q != prop]
        if others:
            print(f"  also fails here: {', '.join(others)}", file=stream)
        print(f"  spec: {path}", file=stream)
        print(f"  reproduce: tvswarm fuzz {path} --replay", file=stream)
        print(f"             tvswarm simulate {path} --out {path.with_suffix('')}", file=stream)


def replay(text: str, backend: str = "sympy", limit: bool = True, stream=None) -> int:
    """The properties of exactly this spec (its own horizon, step and start)."""
    stream = stream or sys.stdout
    from symbolic.spec import parse_spec
    p = parse_spec(text)
    fz = Fuzzer(text, p.simulation.t_end, p.simulation.dt, backend, limit)
    o = fz.outcome(Perturbation())
    print(f"tvswarm fuzz --replay {p.name}: {o.message}", file=stream)
    for r in o.results.values():
        print("  " + r.to_text(), file=stream)
    return 1 if o.failed() else 0
