"""One agent's controller as an FMI 3.0 Co-Simulation FMU, ``NAME_controller.fmu``
(``tvswarm export --to fmu``), built from the generated C (run-time parameters) and the
hooks ``frame/fmu_controller.c``.

Variables (structured names; N − 1 padded neighbour rows, row k = 1..N−1):

* parameters: ``i`` (Int32, the agent index 1..N) and every field of ``NAME_params``
  (:func:`codegen.fmu.params.param_variables`);
* inputs: ``x[c]``, ``v[c]`` (double integrator; unused otherwise), ``n`` (Int32, the
  number of valid rows), ``nb[k].id`` (Int32, agent index j), ``nb[k].rel_x[c]`` =
  x_i − x_j, ``nb[k].rel_v[c]`` = v_i − v_j (a law with an internal velocity: z_i −
  z_j), ``nb[k].initial`` (Int32, 1 if the pair were neighbours at t = 0);
* outputs: ``u[c]``, the applied input u_i, and ``z[q]``, the law state (a law with
  state only);
* estimator laws: inputs ``nb[k].est[q]`` (the neighbours' estimates ŷ_j) and outputs
  ``yhat[q]`` (the agent's own, which it sends).

The law is the generated C's (``NAME_control`` for the paper's law, else
``NAME_control_law`` with the state integrated by explicit Euler over each step).
"""

from __future__ import annotations

from pathlib import Path

from codegen.c.params import macro_prefix

from . import FRAME_DIR, FmuModel, Variable, build_fmu, generated_c, scalar_defines
from .params import param_variables

HOOKS = FRAME_DIR / "fmu_controller.c"


def controller_model(der) -> FmuModel:
    """The controller model of ``der``'s spec (module docstring)."""
    p = getattr(der, "problem", der)     # a Derivation, or a Problem (casadi backend)
    N, m = p.N, p.m
    nmax = max(N - 1, 1)
    prog = p.law.program(p.dynamics)
    Z = prog.state_dim(m, N)
    comp = [f"component {s}" for s in p.state]
    vs: list[Variable] = [Variable("time", "Float64", "independent", "continuous", "time t",
                                   None, "s")]
    params, reader = param_variables(p, 1)
    vs += params
    vr = {"X": len(vs)}
    vs += [Variable(f"x[{c + 1}]", "Float64", "input", "continuous",
                    f"own position x_i, {comp[c]}", 0.0, "m") for c in range(m)]
    vr["V"] = len(vs)
    vs += [Variable(f"v[{c + 1}]", "Float64", "input", "continuous",
                    f"own velocity v_i, {comp[c]} (double integrator; unused otherwise)",
                    0.0, "m/s") for c in range(m)]
    vr["REL_X"] = len(vs)
    vs += [Variable(f"nb[{k + 1}].rel_x[{c + 1}]", "Float64", "input", "continuous",
                    f"neighbour row {k + 1}: x_i - x_j, {comp[c]}", 0.0, "m")
           for k in range(nmax) for c in range(m)]
    vr["REL_V"] = len(vs)
    vs += [Variable(f"nb[{k + 1}].rel_v[{c + 1}]", "Float64", "input", "continuous",
                    f"neighbour row {k + 1}: v_i - v_j"
                    + (" (z_i - z_j, the internal velocities)" if prog.internal_velocity
                       else "") + f", {comp[c]}", 0.0, "m/s")
           for k in range(nmax) for c in range(m)]
    est = prog.estimator
    Q = est.dim(m) if est is not None else 0
    if est is not None:    # law estimator: the neighbours' estimates in, the agent's out
        vr["EST"] = len(vs)
        vs += [Variable(f"nb[{k + 1}].est[{q + 1}]", "Float64", "input", "continuous",
                        f"neighbour row {k + 1}: its estimate yhat_j[{q}] "
                        f"({p.name}_estimate of agent j)", 0.0)
               for k in range(nmax) for q in range(Q)]
    vr["U"] = len(vs)
    vs += [Variable(f"u[{c + 1}]", "Float64", "output", "continuous",
                    f"applied input u_i, {comp[c]}", None,
                    "m/s" if p.dynamics == "single" else "m/s2") for c in range(m)]
    vr["Z"] = len(vs)
    vs += [Variable(f"z[{q + 1}]", "Float64", "output", "continuous",
                    f"law state z_i[{q}] ({', '.join(s.doc for s in prog.state)})", None)
           for q in range(Z)]
    if est is not None:
        vr["YHAT"] = len(vs)
        vs += [Variable(f"yhat[{q + 1}]", "Float64", "output", "continuous",
                        f"the agent's estimate yhat_i[{q}], to send to its neighbours", None)
               for q in range(Q)]
    vr["I"] = len(vs)
    vs.append(Variable("i", "Int32", "parameter", "fixed", f"agent index i (1..{N})", 1))
    vr["N"] = len(vs)
    vs.append(Variable("n", "Int32", "input", "discrete",
                       f"number of valid neighbour rows (0..{nmax}); rows beyond are ignored",
                       0))
    vr["IDS"] = len(vs)
    vs += [Variable(f"nb[{k + 1}].id", "Int32", "input", "discrete",
                    f"neighbour row {k + 1}: agent index j (selects d_ij"
                    + (" and beta_ij)" if prog.edge_gains else ")"), 0) for k in range(nmax)]
    vr["INITIAL"] = len(vs)
    vs += [Variable(f"nb[{k + 1}].initial", "Int32", "input", "discrete",
                    f"neighbour row {k + 1}: 1 if the pair were neighbours at t = 0", 0)
           for k in range(nmax)]
    header = "\n".join([*(f"#define TVS_VR_{k} {v}" for k, v in vr.items()), reader])
    law = "" if p.law.is_default else f", law [{p.law.label}]"
    return FmuModel(f"{p.name}_controller",
                    f"tvswarm: agent i's controller of {p.name!r} ({p.dynamics} integrator"
                    f"{law}), the generated C", tuple(vs), HOOKS, header, None,
                    p.simulation.t_end)


def export_controller_fmu(der, out: str | Path, backend: str = "sympy",
                          scalar: str = "double") -> Path:
    """Write ``out/NAME_controller.fmu`` (module docstring); its path."""
    p = getattr(der, "problem", der)
    extra = scalar_defines(p.name, scalar)
    model = controller_model(der)
    with generated_c(der, backend) as gen:
        defines = [f"TVS_NAME={p.name}", f"TVS_UNAME={macro_prefix(p.name)}",
                   f'TVS_HEADER="{p.name}.h"', *(() if p.law.is_default else ("TVS_LAW",)),
                   *(("TVS_LAW_EST",) if p.law.program(p.dynamics).estimator is not None
                     else ()), *extra]
        return build_fmu(model, Path(out) / f"{model.identifier}.fmu", [gen / f"{p.name}.c"],
                         include_dirs=(gen,), defines=defines)
