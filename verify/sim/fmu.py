"""The closed-loop swarm as an FMI 3.0 Co-Simulation FMU (``tvswarm export --to fmu``).

:func:`export_swarm_fmu` generates the spec's controller (run-time parameters), and
builds ``NAME_swarm.fmu`` from it, the simulation harness (``harness/sim.c``, compiled
with the same flags and law macros as for ``tvswarm simulate``) and the model hooks
``harness/fmu_swarm.c`` in the FMI frame of :mod:`codegen.fmu`.  The FMU steps the
harness's own time loop (sim.h ``tvs_start`` / ``tvs_step_to``) at the spec's fixed step
dt, so its trajectory is ``tvswarm simulate``'s.

Variables (structured names): parameters, every field of ``NAME_params`` (alpha,
beta, tau, R, d or d[i,j], epsilon, gamma, the cost parameters;
:func:`codegen.fmu.params.param_variables`) and the initial state ``agent[i].x0[k]``
(``agent[i].v0[k]``, double integrator; the spec's start); outputs ``agent[i].x[k]``,
``agent[i].v[k]`` (the single integrator's commanded velocity u_i), ``xstar[k]``
(Eq. xstar1), ``centre_error`` and ``min_distance``.  A communication point must be a
multiple of dt (or the stop time).
"""

from __future__ import annotations

from pathlib import Path

from codegen.fmu import FmuModel, Variable, build_fmu, generated_c, scalar_defines
from codegen.fmu.params import param_variables
from symbolic.derive import Derivation
from verify.sim.harness.build import HARNESS_DIR, SIM_C, compile_flags
from verify.sim.harness.loader import law_defines
from verify.sim.initial import initial_state
from verify.sim.trajectory import INTEGRATORS

HOOKS = HARNESS_DIR / "fmu_swarm.c"


def swarm_model(der: Derivation) -> FmuModel:
    """The swarm model of ``der``'s spec (a Derivation or a Problem; module docstring)."""
    p = getattr(der, "problem", der)     # a Derivation, or a Problem (casadi backend)
    N, m, sim = p.N, p.m, p.simulation
    dbl = p.dynamics == "double"
    lu, vu = "m", "m/s"
    vs: list[Variable] = [Variable("time", "Float64", "independent", "continuous",
                                   "time t", None, "s")]
    params, reader = param_variables(p, 1)
    vs += params
    x0, v0 = initial_state(p)
    vr = {}
    vr["X0"] = len(vs)
    vs += [Variable(f"agent[{i + 1}].x0[{k + 1}]", "Float64", "parameter", "fixed",
                    f"initial position x_{i + 1}(0), component {p.state[k]}",
                    float(x0[i, k]), lu) for i in range(N) for k in range(m)]
    vr["V0"] = len(vs) if dbl else -1
    if dbl:
        vs += [Variable(f"agent[{i + 1}].v0[{k + 1}]", "Float64", "parameter", "fixed",
                        f"initial velocity v_{i + 1}(0), component {p.state[k]}",
                        float(v0[i, k]), vu) for i in range(N) for k in range(m)]
    vr["X"] = len(vs)
    vs += [Variable(f"agent[{i + 1}].x[{k + 1}]", "Float64", "output", "continuous",
                    f"position x_{i + 1}, component {p.state[k]}", None, lu)
           for i in range(N) for k in range(m)]
    vr["V"] = len(vs)
    vs += [Variable(f"agent[{i + 1}].v[{k + 1}]", "Float64", "output", "continuous",
                    (f"velocity v_{i + 1}" if dbl else f"commanded velocity u_{i + 1}")
                    + f", component {p.state[k]}", None, vu)
           for i in range(N) for k in range(m)]
    vr["XSTAR"] = len(vs)
    vs += [Variable(f"xstar[{k + 1}]", "Float64", "output", "continuous",
                    f"x*(t) = argmin sum_i f_i(x, t), component {p.state[k]}", None, lu)
           for k in range(m)]
    vr["CENTRE"] = len(vs)
    vs.append(Variable("centre_error", "Float64", "output", "continuous",
                       "||(1/N) sum_i x_i - x*(t)||, the tracking error of the centre", None,
                       lu))
    vr["MIN"] = len(vs)
    vs.append(Variable("min_distance", "Float64", "output", "continuous",
                       "least distance ||x_i - x_j|| over neighbour pairs (r < R)", None, lu))
    header = "\n".join([f"#define TVS_FMU_DT {sim.dt!r}", f"#define TVS_FMU_T_END {sim.t_end!r}",
                        f"#define TVS_FMU_INTEGRATOR {INTEGRATORS.index(sim.integrator)}",
                        *(f"#define TVS_VR_{k} {v}" for k, v in vr.items()), reader])
    law = "" if p.law.is_default else f", law [{p.law.label}]"
    return FmuModel(f"{p.name}_swarm",
                    f"tvswarm: the closed-loop swarm of {p.name!r} ({N} agents, {p.dynamics} "
                    f"integrator{law}), the harness's fixed-step run (dt = {sim.dt:g})",
                    tuple(vs), HOOKS, header, sim.dt, sim.t_end)


def export_swarm_fmu(der: Derivation, out: str | Path, backend: str = "sympy",
                     scalar: str = "double") -> Path:
    """Write ``out/NAME_swarm.fmu`` (module docstring); its path."""
    p = getattr(der, "problem", der)
    model = swarm_model(der)
    with generated_c(der, backend) as gen:
        flags = compile_flags(gen, p.name, (), law_defines(p) + scalar_defines(p.name, scalar))
        return build_fmu(model, Path(out) / f"{model.identifier}.fmu",
                         [SIM_C, gen / f"{p.name}.c"], include_dirs=(HARNESS_DIR, gen),
                         defines=[f[2:] for f in flags if f.startswith("-D")])
