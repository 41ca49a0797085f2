"""tvswarm sweep: grid syntax, run-time gains in the C harness, a tiny Dask sweep
(runs.csv rows, figures, resume, failures recorded)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from common import spec_text
from symbolic.derive import derive
from symbolic.spec import load_spec, parse_spec
from verify import sweep
from verify.cli import main
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build

ROOT = Path(__file__).resolve().parents[1]

TINY_KEYS = dict(name="tiny_sweep", dynamics="single", agents=3, state=["rx", "ry"],
                 cost="(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2", alpha=1.0, beta=3.0,
                 tau=1.0, radius=5.0, spacing=0.5, t_end=1.0, dt=1.0e-3, initial_box=2.0)
TINY = spec_text(**TINY_KEYS)

FAST = dict(t_end=0.2, dt=2e-3, n_workers=1, processes=False, progress=False)


@pytest.fixture(scope="module")
def tiny_spec(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "tiny.toml"
    p.write_text(TINY)
    return p


def _csv_rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------
# grid syntax
# ---------------------------------------------------------------------------


def test_parse_grid_linspace_inclusive():
    axes = sweep.parse_grid("beta=1:40:20, alpha=0:10:5")
    assert [a.name for a in axes] == ["beta", "alpha"]
    assert axes[0].values == tuple(np.linspace(1, 40, 20))
    assert axes[0].values[0] == 1.0 and axes[0].values[-1] == 40.0
    assert axes[1].values == (0.0, 2.5, 5.0, 7.5, 10.0)
    assert sweep.parse_grid("tau=2:2:1")[0].values == (2.0,)


@pytest.mark.parametrize("text, token", [
    ("beta=1:2", "beta=1:2"),
    ("gamma=1:2:3", "gamma=1:2:3"),
    ("beta=1:x:3", "beta=1:x:3"),
    ("beta=1:2:0", "beta=1:2:0"),
    ("beta=1:2:2.5", "beta=1:2:2.5"),
    ("beta=0:2:3", "beta=0:2:3"),
    ("alpha=-1:2:3", "alpha=-1:2:3"),
    ("beta=1:2:1", "beta=1:2:1"),
    ("beta", "beta"),
    ("beta=1:inf:2", "beta=1:inf:2"),
    ("beta=1:2:2,beta=3:4:2", "beta=3:4:2"),
])
def test_grid_errors_name_the_token(text, token):
    with pytest.raises(sweep.GridError) as e:
        sweep.parse_grid(text)
    assert repr(token) in str(e.value)


def test_grid_empty_token():
    with pytest.raises(sweep.GridError, match="empty token"):
        sweep.parse_grid("beta=1:2:2,,alpha=0:1:2")


def test_tau_rejected_for_double_integrator():
    p = load_spec(ROOT / "examples" / "paper_double.toml")
    with pytest.raises(sweep.GridError, match="tau is only used by the single integrator"):
        sweep.check_axes(sweep.parse_grid("tau=1:2:2"), p)


def test_cli_grid_error_exit_code(tiny_spec, tmp_path, capsys):
    rc = main(["sweep", str(tiny_spec), "--grid", "beta=1:2", "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "'beta=1:2'" in capsys.readouterr().err


def test_columns_hold_every_scalar_metric():
    """Every scalar compute_metrics produces (single and double) has a runs.csv column."""
    from verify.sim.metrics import compute_metrics
    from verify.sim.trajectory import Trajectory
    from verify.sim.xstar import OptimalTrajectory
    for name in ("paper_single", "paper_double"):
        p = load_spec(ROOT / "examples" / f"{name}.toml")
        der = derive(p)
        K, N, m = 3, p.N, p.m
        x = np.random.default_rng(0).uniform(-1, 1, (K, N, m))
        tr = Trajectory(t=np.arange(K) * 0.1, x=x, v=np.zeros((K, N, m)),
                        min_distance=np.ones(K), edges_lost=np.zeros(K, int), W=np.ones(K),
                        W1=np.ones(K), max_phi_l1=np.ones(K), pi_phi_norm=np.ones(K),
                        sign_switches=np.zeros(K, int), edges=np.ones(K, int), status="ok",
                        failure_time=None, failure_agents=(), message="ok", steps=K,
                        wall_seconds=1.0, dynamics=1 if p.dynamics == "single" else 2,
                        integrator="euler", dt=0.1, R=p.swarm.R, source="test")
        opt = OptimalTrajectory(tr.t, np.zeros((K, m)), np.zeros((K, m)), "closed form")
        vals = compute_metrics(der, tr, opt).values
        scalars = {k for k, v in vals.items()
                   if isinstance(v, (int, float, str, np.floating, np.integer)) or v is None}
        assert scalars <= set(sweep.COLUMNS), scalars - set(sweep.COLUMNS)


# ---------------------------------------------------------------------------
# run-time gains in the C harness
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper_single", "paper_double"])
def test_runtime_gains_equal_to_compiled_reproduce_euler_exactly(name, tmp_path):
    p = load_spec(ROOT / "examples" / f"{name}.toml")
    lib = load_harness(generate_and_build(derive(p), tmp_path), p.name)
    x0, v0 = initial_state(p, 3)
    v = v0 if p.dynamics == "double" else None
    ref = simulate(lib, x0, v, 0.5, 1e-3, 5, "euler")
    got = simulate(lib, x0, v, 0.5, 1e-3, 5, "euler", alpha=lib.alpha, beta=lib.beta)
    assert ref.status == got.status == "ok"
    for k in ("t", "x", "v", "min_distance", "edges_lost", "W", "W1", "max_phi_l1",
              "pi_phi_norm", "sign_switches", "edges"):
        a, b = getattr(ref, k), getattr(got, k)
        assert np.array_equal(a, b, equal_nan=True), k      # bit for bit
    for integ in ("implicit-sgn", "implicit-sgn-coupled"):
        a = simulate(lib, x0, v, 0.2, 1e-3, 5, integ)
        b = simulate(lib, x0, v, 0.2, 1e-3, 5, integ, alpha=lib.alpha, beta=lib.beta)
        assert np.array_equal(a.x, b.x), integ
    other = simulate(lib, x0, v, 0.5, 1e-3, 5, "euler", beta=2 * lib.beta)
    assert not np.array_equal(other.x, ref.x)
    with pytest.raises(ValueError, match="beta must be a finite number"):
        simulate(lib, x0, v, 0.5, 1e-3, 5, "euler", beta=-1.0)
    with pytest.raises(ValueError, match="beta must be a finite number > 0"):
        simulate(lib, x0, v, 0.5, 1e-3, 5, "implicit-sgn", beta=0.0)


# ---------------------------------------------------------------------------
# a tiny sweep on a local Dask cluster
# ---------------------------------------------------------------------------


def test_tiny_sweep_rows_figures_and_resume(tiny_spec, tmp_path, monkeypatch):
    monkeypatch.setenv("TVSWARM_SWEEP_CACHE", str(tmp_path / "worker-cache"))
    out = tmp_path / "sw"
    axes = sweep.parse_grid("beta=2:4:2,tau=0.5:1:2")
    res = sweep.run_sweep(tiny_spec, axes, out, seeds=2, **FAST)
    assert res.executed == 8 and res.skipped == 0
    rows = _csv_rows(out / "runs.csv")
    assert tuple(rows[0]) == sweep.COLUMNS
    keys = {(float(r["beta"]), float(r["tau"]), int(r["seed"])) for r in rows}
    assert keys == {(b, t, s) for b in (2.0, 4.0) for t in (0.5, 1.0) for s in (0, 1)}
    assert len(rows) == 8
    for r in rows:
        assert r["status"] == "ok", r["error"]
        assert float(r["alpha"]) == 1.0                       # the spec's alpha
        assert r["spec"] == "tiny_sweep" and int(r["steps"]) == 100
        assert math.isfinite(float(r["center_error_tail_max"]))
    # one generated controller per tau in DIR; the worker built one library per tau in
    # its own cache, none in DIR
    assert len(list((out / "build").glob("tau*/c/tiny_sweep.c"))) == 2
    assert not list(out.rglob("*.so"))
    assert len(list((tmp_path / "worker-cache").glob("*/build/libtvsim_tiny_sweep-*.so"))) == 2
    assert {r["worker"] for r in rows} and all(r["worker"] for r in rows)
    assert len(res.bounds) == 2 and all(b["certified"] > 0 for b in res.bounds.values())
    names = {f.name for f in res.figures}
    assert {"heatmap_share_ok.png", "heatmap_center_error_tail_median.png",
            "heatmap_W_tail_median.png"} <= names
    for f in res.figures:
        assert f.stat().st_size > 1000
    assert len(_csv_rows(out / "summary.csv")) == 4
    # seeds differ: different initial states, different outcomes
    by_seed = {r["seed"]: r["min_distance"] for r in rows if r["beta"] == "2.0" and r["tau"] == "0.5"}
    assert by_seed["0"] != by_seed["1"]

    again = sweep.run_sweep(tiny_spec, axes, out, seeds=2, **FAST)
    assert again.executed == 0 and again.skipped == 8
    assert len(_csv_rows(out / "runs.csv")) == 8

    # a cut-short last line (interrupted write) is dropped, and that run redone
    with open(out / "runs.csv", "a") as f:
        f.write("1.0,2.0,0.5,7,ok,,partial")
    more = sweep.run_sweep(tiny_spec, axes, out, seeds=3, plots=False, **FAST)
    assert more.executed == 4 and more.skipped == 8
    rows = _csv_rows(out / "runs.csv")
    assert len(rows) == 12 and all(r["status"] == "ok" for r in rows)

    with pytest.raises(sweep.SweepError, match="other settings"):
        sweep.run_sweep(tiny_spec, axes, out, seeds=2, **{**FAST, "dt": 1e-3})


def test_failed_runs_are_recorded_not_raised(tiny_spec, tmp_path, monkeypatch):
    real = sweep.simulate_one

    def flaky(ctx, alpha, beta, seed):
        if seed == 1:
            raise RuntimeError("injected failure")
        return real(ctx, alpha, beta, seed)

    monkeypatch.setattr(sweep.runner, "simulate_one", flaky)   # in-process worker (processes=False)
    out = tmp_path / "fail"
    # beta = 400 at dt = 0.02: each sgn step jumps 8 > R, the initial edges break
    axes = sweep.parse_grid("beta=2:400:2")
    res = sweep.run_sweep(tiny_spec, axes, out, seeds=2, **{**FAST, "dt": 2e-2})
    rows = {(float(r["beta"]), int(r["seed"])): r for r in _csv_rows(out / "runs.csv")}
    assert len(rows) == 4 and res.failed == 3
    for b in (2.0, 400.0):
        assert rows[(b, 1)]["status"] == "error"
        assert rows[(b, 1)]["error"] == "RuntimeError: injected failure"
    assert rows[(2.0, 0)]["status"] == "ok" and rows[(2.0, 0)]["error"] == ""
    bad = rows[(400.0, 0)]
    assert bad["status"] in ("edge_lost", "collision", "nonfinite")
    assert bad["error"] == bad["message"] != ""
    assert float(bad["t_end_reached"]) < 0.2
    # 1-D grid: curves instead of heat maps
    assert {"curve_share_ok.png", "curve_center_error_tail_median.png"} <= \
        {f.name for f in res.figures}
    summary = {float(s["beta"]): s for s in _csv_rows(out / "summary.csv")}
    assert float(summary[2.0]["share_ok"]) == 0.5 and float(summary[400.0]["share_ok"]) == 0.0
    # resuming does not retry recorded failures
    monkeypatch.setattr(sweep, "simulate_one", real)
    again = sweep.run_sweep(tiny_spec, axes, out, seeds=2, plots=False, **{**FAST, "dt": 2e-2})
    assert again.executed == 0


SETTINGS = {"t_end": 0.1, "dt": 1e-3, "integrator": "euler", "record_every": 10}


def _bundle(tmp_path) -> sweep.CBundle:
    der = derive(sweep.runner.sweep_problem(TINY, SETTINGS, 1.0))
    from codegen.emit import generate
    generate(der, tmp_path / "c")
    return sweep.make_bundle(tmp_path / "c", der.problem.name)


def test_bundle_builds_in_the_worker_cache_and_rows_are_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("TVSWARM_SWEEP_CACHE", str(tmp_path / "cache"))
    b = _bundle(tmp_path)
    assert {f for f, _ in b.files} >= {"tiny_sweep.c", "tiny_sweep.h"} and b.size > 1000
    rows = sweep.run_batch(TINY, SETTINGS, b, 1.0, [(1.0, 2.0, 0)])
    assert rows[0]["status"] == "ok", rows[0]["error"]
    assert len(list((tmp_path / "cache").glob(f"{b.digest[:24]}/build/*.so"))) == 1
    text = sweep.rows_to_text(rows)
    assert text.count("\n") == 1
    assert parse_spec(TINY).name == "tiny_sweep"


def test_worker_without_compiler_or_with_other_harness_raises_naming_it(tmp_path, monkeypatch):
    monkeypatch.setenv("TVSWARM_SWEEP_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setattr(sweep.runner, "_WORKER_CACHE", {})    # a fresh worker process
    b = _bundle(tmp_path)
    with pytest.raises(sweep.WorkerSetupError, match="no-such-cc.*not found") as e:
        sweep.run_batch(TINY, SETTINGS, b, 1.0, [(1.0, 2.0, 0)])
    assert "worker " in str(e.value) and "cannot build the simulation harness" in str(e.value)
    from dataclasses import replace
    with pytest.raises(sweep.WorkerSetupError, match="differs from the client's"):
        sweep.run_batch(TINY, SETTINGS, replace(b, sim_digest="0" * 64), 1.0, [(1.0, 2.0, 0)])
    with pytest.raises(sweep.WorkerSetupError, match="corrupted"):
        sweep.run_batch(TINY, SETTINGS, replace(b, files=b.files[:1]), 1.0, [(1.0, 2.0, 0)])


def test_summary_required_beta_follows_the_dynamics():
    """summary.csv's required_beta_sampled is the gain condition of the spec's own
    theorem: max ‖φ_i‖₁ (single) but the gain ratio ‖(Π⊗I)Φ‖₂/√λ₂ (double), which once
    held max ‖φ_i‖₁ for the double integrator too (issue 14, item 7)."""
    from verify.sweep.grid import Axis
    from verify.sweep.store import COLUMNS
    row = {c: "" for c in COLUMNS}
    row.update(alpha="10", beta="20", tau="", seed="0", status="ok", max_phi_l1_max="30.8",
               gain_ratio_max="6.8", edges_lost="0")
    axes = (Axis("beta", (20.0,)),)
    points = [{"alpha": 10.0, "beta": 20.0, "tau": None}]
    double = sweep.summarize([row], axes, points, "double")[0]
    single = sweep.summarize([row], axes, points, "single")[0]
    assert double["required_beta_sampled"] == 6.8 and single["required_beta_sampled"] == 30.8
    assert double["max_phi_l1_max"] == 30.8


def test_a_law_spec_is_refused_not_swept_with_the_printed_law(tmp_path):
    """The sweep's run-time-gain loop is the printed law's: a spec with a [law] table is
    refused with the key, not silently swept under another law."""
    spec = tmp_path / "law.toml"
    spec.write_text(spec_text(**TINY_KEYS, law={"blocks": ["pairwise"]}))
    with pytest.raises(sweep.SweepError, match="law.blocks: tvswarm sweep runs the printed law"):
        sweep.run_sweep(spec, sweep.parse_grid("beta=1:2:2"), tmp_path / "out", seeds=1)


def test_certified_bound_says_which_lambda2_it_uses():
    """The sweep's certified β bound divides by the path-graph λ₂ (the seeds start from
    different graphs) and says so; `check` uses the spec's own start (issue 14, item 7)."""
    from verify.sweep.engine import _bounds
    double = derive(parse_spec(spec_text(**(TINY_KEYS | dict(dynamics="double", tau=None)))))
    b = _bounds(double, None)
    assert b["lambda2"].startswith("path graph (worst connected graph on N nodes) =")
    assert _bounds(derive(parse_spec(TINY)), None)["lambda2"] is None
