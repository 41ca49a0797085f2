"""The run-time ``NAME_params`` of the generated C as FMU parameters: one scalar
variable per field (per-agent cost parameters ``w[i]``, a per-pair spacing table
``d[i,j]`` for i < j, written to both d_ij and d_ji), and the C that copies them into
the struct (``tvs_fmu_read_params``).  Read generically from
:func:`codegen.c.params.param_rows` and :func:`codegen.compiled.params_struct`."""

from __future__ import annotations

from codegen.c.params import param_rows
from codegen.compiled import params_struct

from . import Variable

#: units of the fields with a physical dimension (lengths in the spec's unit, as m)
FIELD_UNITS = {"R": "m", "d": "m", "epsilon": None}


def param_variables(problem, first_vr: int) -> tuple[list[Variable], str]:
    """(the parameter variables, C of ``tvs_fmu_read_params(f64, p)``); the variables
    get value references from ``first_vr`` on, in order."""
    N = problem.N
    docs = {field: doc for _, field, _, doc in param_rows(problem)}
    spec_values = _spec_values(problem)
    out: list[Variable] = []
    body: list[str] = []
    for field, ctype in params_struct(problem)._fields_:
        length = getattr(ctype, "_length_", 1)
        unit = FIELD_UNITS.get(field)
        vals = spec_values[field]
        if length == 1:
            body.append(f"    p->{field} = f64[{first_vr + len(out)}];")
            out.append(Variable(field, "Float64", "parameter", "fixed", docs[field],
                                vals, unit))
        elif length == N:
            for i in range(N):
                body.append(f"    p->{field}[{i}] = f64[{first_vr + len(out)}];")
                out.append(Variable(f"{field}[{i + 1}]", "Float64", "parameter", "fixed",
                                    f"{docs[field]} (agent {i + 1})", vals[i], unit))
        else:                        # the N x N spacing table: the pairs i < j
            for i in range(N):
                for j in range(i + 1, N):
                    vr = first_vr + len(out)
                    body.append(f"    p->{field}[{i * N + j}] = p->{field}[{j * N + i}] = "
                                f"f64[{vr}];")
                    out.append(Variable(f"{field}[{i + 1},{j + 1}]", "Float64", "parameter",
                                        "fixed", f"spacing d_ij of the pair ({i + 1}, "
                                        f"{j + 1}) (= d_ji)", vals[i * N + j], unit))
    fn = (f"static void tvs_fmu_read_params(const double *f64, {problem.name}_params *p)\n"
          "{\n" + "\n".join(body) + "\n}")
    return out, fn


def _spec_values(problem) -> dict:
    """Each field's spec value (a number, or the flat list of an array field), as
    ``NAME_params_default`` holds them (codegen.c.params.param_rows' defaults)."""
    g, law = problem.gains, problem.law
    out = {"alpha": g.alpha, "beta": g.beta, "tau": g.tau, "R": problem.swarm.R,
           "epsilon": law.epsilon, "gamma": law.gamma}
    if problem.swarm.uniform:
        out["d"] = problem.swarm.d
    else:
        out["d"] = [v for row in problem.swarm.spacing_matrix(problem.N) for v in row]
    for par in problem.parameters:
        out[par.name] = list(par.value) if par.per_agent else par.value
    return out
