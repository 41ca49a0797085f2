"""End to end: spec -> generated C -> harness -> metrics/plots; clear errors for
starts the theorems exclude.  Measures, does not assert the paper's claims."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from symbolic.derive import derive
from symbolic.assumptions import check_assumptions
from symbolic.spec import load_spec, parse_spec
from verify.cli import main
from verify.sim.initial import InitialStateError, check_initial, initial_state
from verify.report.plots import plot_result
from verify.sim.pipeline import run_spec, with_overrides
from verify.sim.xstar import optimal_trajectory

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", params=["paper_single", "paper_double"])
def short_run(request, tmp_path_factory):
    p = load_spec(ROOT / f"examples/{request.param}.toml")
    p = with_overrides(p, t_end=1.0, dt=1e-3)
    out = tmp_path_factory.mktemp(request.param)
    return plot_result(run_spec(p, out, log=lambda *_: None))


def test_metrics_json_schema(short_run):
    doc = json.loads((short_run.out / "metrics.json").read_text())
    K = len(doc["t"])
    common = {"center_error": K, "min_distance_series": K, "lambda2": K, "W": K, "W1": K,
              "sign_switch_rate": K, "max_phi_l1_series": K}
    for key, n in common.items():
        assert len(doc[key]) == n, key
    for key in ("center_error_tail_max", "min_distance", "edges_lost", "lambda2_min",
                "wall_seconds", "agent_steps_per_second", "status"):
        assert key in doc
    assert len(doc["max_phi_l1"]) == doc["N"]
    if doc["dynamics"] == "double":
        for key in ("velocity_error", "velocity_spread", "gain_ratio", "pi_phi_norm"):
            assert len(doc[key]) == K
        assert "velocity_error_tail_max" in doc
    assert doc["status"] == "ok" and doc["t_end_reached"] == pytest.approx(1.0)
    assert all(v is None or math.isfinite(v) for v in doc["center_error"])


def test_figures_are_written(short_run):
    for name in ("trajectories", "center_error", "min_distance", "lambda2", "beta_condition"):
        path = short_run.figures[name]
        assert path.stat().st_size > 5000 and path.read_bytes()[:4] == b"\x89PNG"


def test_metrics_agree_with_the_trajectory(short_run):
    m, traj = short_run.metrics.values, short_run.trajectory
    # independent recomputation of the centre error from the raw records
    err = np.linalg.norm(traj.x.mean(axis=1) - short_run.optimal.x, axis=1)
    assert np.allclose(m["center_error"], err)
    rel = traj.x[:, :, None, :] - traj.x[:, None, :, :]
    dist = np.linalg.norm(rel, axis=-1) + np.eye(traj.x.shape[1]) * 1e9
    assert m["min_distance"] == pytest.approx(dist.min(), rel=1e-12)


def test_closed_form_and_newton_xstar_agree():
    der = derive(load_spec(ROOT / "examples/paper_double.toml"))
    times = np.linspace(0, 10, 7)
    closed = optimal_trajectory(der, check_assumptions(der), times)
    newton = optimal_trajectory(der, None, times)
    assert closed.method == "closed form" and newton.method == "newton"
    assert np.allclose(closed.x, newton.x, atol=1e-10)
    assert np.allclose(closed.v, newton.v, atol=1e-10)


SPEC = (ROOT / "examples/paper_single.toml").read_text()


def test_coincident_start_is_a_clear_error(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC + "positions = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], "
                           "[1.0, 1.0], [2.0, 0.0]]\n")
    assert main(["simulate", str(spec), "--out", str(tmp_path / "o"), "--t-end", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "agents 1 and 2" in err and "Traceback" not in err


def test_disconnected_start_is_a_clear_error(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC + "positions = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [30.0, 0.0], "
                           "[31.0, 0.0], [32.0, 0.0]]\n")
    assert main(["simulate", str(spec), "--out", str(tmp_path / "o"), "--t-end", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "disconnected" in err and "agent 4" in err


def test_random_initial_states_are_admissible():
    p = load_spec(ROOT / "examples/paper_single.toml")
    for seed in range(5):
        x0, v0 = initial_state(p, seed)
        assert check_initial(x0, p.swarm.R, 0.2 * p.swarm.d) is None
        assert np.all(np.abs(x0) <= p.simulation.initial_box / 2)


def test_impossible_box_is_reported():
    p = parse_spec(SPEC.replace("initial_box = 3.0", "initial_box = 1000.0"))
    with pytest.raises(InitialStateError, match="initial_box"):
        initial_state(p)


def test_simulate_cli_writes_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", str(ROOT / "examples/paper_double.toml"), "--out", str(out),
                 "--t-end", "0.5", "--dt", "1e-3", "--integrator", "implicit-sgn"])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["integrator"] == "implicit-sgn" and doc["dt"] == 1e-3
    assert (out / "trajectories.png").exists()


@pytest.mark.parametrize("name, integrator", [("paper_single", "euler"), ("paper_double", "euler"),
                                              ("paper_single", "implicit-sgn")])
def test_generated_harness_matches_numpy_reference(tmp_path, name, integrator):
    """The compiled generated controller in the C loop and the lambdified SymPy
    terms in the NumPy loop give the same trajectory on a short horizon."""
    from verify.sim.harness.loader import load_harness, simulate
    from verify.sim.pipeline import generate_and_build
    from verify.sim.reference import simulate_reference
    from symbolic.numeric import NumericTerms

    p = load_spec(ROOT / f"examples/{name}.toml")
    der = derive(p)
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, v0 = initial_state(p)
    v0 = v0 if p.dynamics == "double" else None
    c = simulate(lib, x0, v0, 0.3, 1e-3, 10, integrator)
    ref = NumericTerms(der)
    r = simulate_reference(ref.phi, ref.potential_grad, x0, v0, 0.3, 1e-3, 10, p.gains.alpha,
                           p.gains.beta, p.swarm.R, p.dynamics, integrator=integrator, d=p.swarm.d)
    assert c.status == r.status == "ok"
    assert c.x.shape == r.x.shape
    # same scheme, same operations up to rounding; a sgn argument within rounding of
    # 0 could flip differently (a jump of 2*beta*dt), which would show as a large error
    assert np.max(np.abs(c.x - r.x)) < 1e-9
    assert np.max(np.abs(c.min_distance - r.min_distance)) < 1e-9
