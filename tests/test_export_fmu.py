"""``tvswarm export --to fmu`` (codegen.fmu, verify.sim.fmu; issue 30), checked with FMPy,
an FMI importer none of us wrote:

* every law's two modelDescription.xml pass FMPy's validation (schema, names, model
  structure, units);
* the compiled FMUs pass ``fmpy.validation.validate_fmu``;
* ``fmpy.simulate_fmu`` of the swarm FMU reproduces the harness run of ``tvswarm
  simulate`` at the same step to 1e-9 (positions, velocities, least distance, and the
  centre error against verify.sim.xstar), for the paper's law and a law with state;
* a parameter changed in FMPy (beta) changes the run as the same change in the harness's
  NAME_params does;
* the controller FMU answers u_i as the generated C (CompiledController), before and
  after a step that integrates the law state.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from codegen.compiled import CompiledController
from codegen.fmu import model_description
from codegen.fmu.controller import controller_model, export_controller_fmu
from symbolic.derive import derive
from symbolic.law import every_law, make_law
from symbolic.spec import load_spec
from verify.cli import main
from verify.sim.fmu import export_swarm_fmu, swarm_model
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build, with_overrides
from verify.sim.xstar import optimal_trajectory

ROOT = Path(__file__).resolve().parents[1]
T_END = 0.3
#: (spec, law blocks): the paper's single-integrator law and a double-integrator law
#: with state (per-edge gains) and a boundary layer
CASES = {"single": ("paper_single", ()), "double": ("paper_double", ("boundary-tanh", "adaptive")),
         "estimator": ("logcosh_estimator", ())}


def _problem(spec, blocks):
    p = load_spec(ROOT / f"examples/{spec}.toml")
    if blocks:
        p = dataclasses.replace(p, law=make_law(list(blocks), dynamics=p.dynamics))
    return with_overrides(p, t_end=T_END, dt=1e-3, record_every=10)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("fmu")
    out = {}
    for key, (spec, blocks) in CASES.items():
        der = derive(_problem(spec, blocks))
        d = root / key
        so = generate_and_build(der, d / "harness")
        out[key] = (der, export_swarm_fmu(der, d), export_controller_fmu(der, d),
                    load_harness(so, der.problem.name))
    return out


@pytest.mark.parametrize("dynamics", ["single", "double"])
def test_every_laws_model_descriptions_pass_fmpy_validation(dynamics, tmp_path):
    """Schema, model structure and units for every law; FMPy's name grammar (a slow
    Earley parse per variable) once per distinct set of names."""
    base = load_spec(ROOT / f"examples/paper_{dynamics}.toml")
    named: set = set()
    for law in every_law(dynamics):
        problem = dataclasses.replace(base, law=law)      # no derivation needed
        for model in (swarm_model(problem), controller_model(problem)):
            d = tmp_path / model.identifier / law.label
            d.mkdir(parents=True)
            (d / "modelDescription.xml").write_text(model_description(model))
            names = tuple(v.name for v in model.variables)
            md = fmpy.read_model_description(str(d / "modelDescription.xml"), validate=True,
                                             validate_variable_names=names not in named,
                                             validate_model_structure=True)
            named.add(names)
            units = {v.name: v.unit for v in md.modelVariables}
            assert units["time"] == "s" and all(v.description for v in md.modelVariables)


def test_the_fmus_pass_fmpy_validation(built):
    for der, swarm, ctl, _ in built.values():
        assert validate_fmu(str(swarm)) == []
        assert validate_fmu(str(ctl)) == []


def _outputs(p):
    N, m = p.N, p.m
    return ([f"agent[{i + 1}].x[{k + 1}]" for i in range(N) for k in range(m)]
            + [f"agent[{i + 1}].v[{k + 1}]" for i in range(N) for k in range(m)]
            + ["centre_error", "min_distance"])


def _fmu_run(p, fmu, start_values=None):
    sim = p.simulation
    h = sim.dt * sim.record_every
    res = fmpy.simulate_fmu(str(fmu), stop_time=sim.t_end, step_size=h, output_interval=h,
                            output=_outputs(p), start_values=start_values or {})
    N, m = p.N, p.m
    X = np.stack([res[o] for o in _outputs(p)[:N * m]], axis=1).reshape(-1, N, m)
    V = np.stack([res[o] for o in _outputs(p)[N * m:2 * N * m]], axis=1).reshape(-1, N, m)
    return res["time"], X, V, res["centre_error"], res["min_distance"]


def _harness_run(p, lib, params=None):
    x0, v0 = initial_state(p)
    sim = p.simulation
    return simulate(lib, x0, v0 if p.dynamics == "double" else None, sim.t_end, sim.dt,
                    sim.record_every, sim.integrator, params=params)


@pytest.mark.parametrize("key", list(CASES))
def test_simulate_fmu_reproduces_the_harness_run(built, key):
    der, swarm, _, lib = built[key]
    p = der.problem
    t, X, V, centre, dmin = _fmu_run(p, swarm)
    traj = _harness_run(p, lib)
    assert np.allclose(t, traj.t, rtol=0, atol=1e-12) and len(t) == len(traj.t) > 10
    assert np.max(np.abs(X - traj.x)) <= 1e-9
    assert np.max(np.abs(V - traj.v)) <= 1e-9
    assert np.max(np.abs(dmin - traj.min_distance)) <= 1e-9
    opt = optimal_trajectory(der, None, traj.t)
    ref_centre = np.linalg.norm(traj.center() - opt.x, axis=1)
    assert np.max(np.abs(centre - ref_centre)) <= 1e-9
    assert np.max(np.abs(X[-1] - X[0])) > 1e-3           # the agents moved


def test_a_parameter_changed_in_fmpy_changes_the_run_as_in_the_harness(built):
    der, swarm, _, lib = built["double"]
    p = der.problem
    params = CompiledController.from_library(lib.lib, der).with_params(beta=0.5).params
    _, X, V, _, _ = _fmu_run(p, swarm, {"beta": 0.5})
    traj = _harness_run(p, lib, params)
    assert np.max(np.abs(X - traj.x)) <= 1e-9 and np.max(np.abs(V - traj.v)) <= 1e-9
    _, X0, _, _, _ = _fmu_run(p, swarm)
    assert np.max(np.abs(X - X0)) > 1e-6                 # beta matters to this run


def _controller(fmu_path):
    md = fmpy.read_model_description(str(fmu_path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="agent")
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


@pytest.mark.parametrize("key", list(CASES))
def test_the_controller_fmu_answers_the_generated_c(built, key):
    der, _, ctl_fmu, _ = built[key]
    p = der.problem
    N, m = p.N, p.m
    c = CompiledController(der, "sympy")
    rng = np.random.default_rng(3)
    fmu, vr = _controller(ctl_fmu)
    i, nb, ini = 2, [1, 4, 5], [True, False, True]
    x, v = rng.uniform(-1, 1, m), rng.uniform(-1, 1, m)
    rx, rv = rng.uniform(0.6, 1.5, (3, m)), rng.uniform(-1, 1, (3, m))
    fmu.instantiate()
    fmu.setInt32([vr["i"]], [i])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([vr[f"x[{k + 1}]"] for k in range(m)], list(x))
    fmu.exitInitializationMode()
    fmu.setFloat64([vr[f"v[{k + 1}]"] for k in range(m)], list(v))
    fmu.setInt32([vr["n"]], [3])
    fmu.setInt32([vr[f"nb[{k + 1}].id"] for k in range(3)], nb)
    fmu.setInt32([vr[f"nb[{k + 1}].initial"] for k in range(3)], [int(b) for b in ini])
    fmu.setFloat64([vr[f"nb[{k + 1}].rel_x[{d + 1}]"] for k in range(3) for d in range(m)],
                   list(rx.ravel()))
    fmu.setFloat64([vr[f"nb[{k + 1}].rel_v[{d + 1}]"] for k in range(3) for d in range(m)],
                   list(rv.ravel()))
    u_vrs = [vr[f"u[{k + 1}]"] for k in range(m)]
    vv = v if p.kernel_dynamics == "double" else None
    g = p.gains
    z = c.state_init(i, x)
    est = p.law.program(p.dynamics).estimator
    kw = {}
    if est is not None:    # the neighbours' estimates in, the agent's own out
        q = est.dim(m)
        rows = c.estimate(i, 0.0, x, z) + rng.uniform(-0.3, 0.3, (3, q))
        fmu.setFloat64([vr[f"nb[{k + 1}].est[{d + 1}]"] for k in range(3) for d in range(q)],
                       list(rows.ravel()))
        kw = {"est": rows}
    u, dz = c.control_law(i, 0.0, x, vv, z, rx, rv, ini, g.alpha, g.beta, nb=nb, **kw)
    assert np.array_equal(fmu.getFloat64(u_vrs), u)
    if est is not None:
        assert np.array_equal(fmu.getFloat64([vr[f"yhat[{d + 1}]"] for d in range(q)]),
                              c.estimate(i, 0.0, x, z))
    h = 0.01
    fmu.doStep(0.0, h)
    u2, _ = c.control_law(i, h, x, vv, z + h * dz, rx, rv, ini, g.alpha, g.beta, nb=nb, **kw)
    assert np.array_equal(fmu.getFloat64(u_vrs), u2)
    assert N - 1 == sum(1 for name in vr if name.endswith(".id"))
    fmu.terminate()
    fmu.freeInstance()


def test_export_command_writes_both_targets_and_a_float_controller(tmp_path, capsys):
    """--to casadi refuses float (CasADi's ABI is double); --to fmu builds the float
    controller (-DNAME_FLOAT): its u_i is the float CompiledController's, bit for bit."""
    spec = str(ROOT / "examples/paper_single.toml")
    assert main(["export", spec, "--to", "casadi", "-o", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c/libpaper_single_control.so").is_file()
    assert main(["export", spec, "--to", "casadi", "--scalar", "float",
                 "-o", str(tmp_path / "cf")]) == 2
    assert "--scalar float" in capsys.readouterr().err
    assert main(["export", spec, "--to", "fmu", "--scalar", "float",
                 "-o", str(tmp_path / "f")]) == 0
    ctl = tmp_path / "f/paper_single_controller.fmu"
    assert not fmpy.validation.validate_fmu(str(ctl))
    der = derive(load_spec(ROOT / "examples/paper_single.toml"))
    p = der.problem
    fmu, vr = _controller(ctl)
    x, rx = np.array([0.3, -0.2]), np.array([[0.7, 0.1], [-0.4, 0.9]])
    fmu.instantiate()
    fmu.setInt32([vr["i"]], [1])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([vr["x[1]"], vr["x[2]"]], list(x))
    fmu.exitInitializationMode()
    fmu.setInt32([vr["n"]], [2])
    fmu.setInt32([vr["nb[1].id"], vr["nb[2].id"]], [2, 3])
    fmu.setInt32([vr["nb[1].initial"], vr["nb[2].initial"]], [1, 1])
    fmu.setFloat64([vr[f"nb[{k + 1}].rel_x[{d + 1}]"] for k in range(2) for d in range(2)],
                   list(rx.ravel()))
    got = np.array(fmu.getFloat64([vr["u[1]"], vr["u[2]"]]))
    f32 = CompiledController(der, "sympy", scalar="float")
    want = f32.control(1, 0.0, x, None, rx, None, [True, True], nb=[2, 3])
    d64 = CompiledController(der, "sympy").control(1, 0.0, x, None, rx, None, [True, True],
                                                   nb=[2, 3])
    assert np.array_equal(got, want) and not np.array_equal(got, d64)
    fmu.terminate()
    fmu.freeInstance()
