"""Issue 14, "First-hour friction": exit codes of `check`, refusing undefined φ_i,
trajectory files and 3-D plots, the Python API, messages, and what plots and `fuzz` skip.

Lean on purpose: the `check` exit-code rule is tested on a stand-in report (the proofs take
~20 s); the slow end-to-end paths run once each on 2 s horizons."""

from __future__ import annotations

import doctest
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
SINGLE = ROOT / "examples/paper_single.toml"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def short(tmp_path, name="short.toml", src=SINGLE, **replace):
    text = src.read_text().replace("t_end = 60.0", "t_end = 2.0").replace("dt = 1.0e-4", "dt = 1.0e-3")
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / name
    p.write_text(text)
    return p


# -- item 9: messages ------------------------------------------------------------------

def test_caret_says_use_double_star(capsys, tmp_path):
    bad = short(tmp_path, **{"(rx - i*sin(0.2*t))**2": "(rx - i*sin(0.2*t))^2"})
    code, _, err = run(capsys, "derive", bad)
    assert code == 2 and err.count("\n") == 1
    assert "cost: use ** for powers, not '^' at column 20" in err


def test_unknown_key_names_the_closest(capsys, tmp_path):
    bad = short(tmp_path, **{"alpha = 2.0": "alpah = 2.0"})
    code, _, err = run(capsys, "derive", bad)
    assert code == 2 and "gains.alpah: unknown key; did you mean alpha?" in err


def test_unknown_key_without_a_close_match_gives_no_guess(capsys, tmp_path):
    bad = short(tmp_path, **{"alpha = 2.0": "alpha = 2.0\nzzz = 1"})
    code, _, err = run(capsys, "derive", bad)
    assert code == 2 and "gains.zzz: unknown key (allowed" in err and "did you mean" not in err


# -- item 1: exit codes of check -------------------------------------------------------

@dataclass(frozen=True)
class _CE:
    source: str


@dataclass(frozen=True)
class _Claim:
    theorem: str
    step: str
    verdict: str
    counterexample: object = None


@dataclass(frozen=True)
class _Gains:
    verdict: str
    beta: float = 5.0
    sampled: float | None = 7.7


class _Report:
    def __init__(self, gains, claims):
        self.gains, self.claims = gains, tuple(claims)

    def to_text(self, verbose=False):
        return "report"

    def to_dict(self):
        return {"claims": [], "gains": {"verdict": self.gains.verdict}}


OK_GAINS = _Gains("meets the certified condition", sampled=1.0)
CASES = [
    (_Report(_Gains("VIOLATED along the simulated trajectory"), []), 1),
    (_Report(OK_GAINS, [_Claim("theoremswarm", "W1dot", "refuted", _CE("spec s"))]), 1),
    (_Report(OK_GAINS, [_Claim("theoremswarm", "Remark", "refuted", _CE("generic"))]), 0),
    (_Report(_Gains("holds along the simulated trajectory but not certified over the region"),
             [_Claim("theoremswarm", "W", "proved")]), 0),
]


@pytest.mark.parametrize("rep, code", CASES)
def test_check_exit_code_rule(capsys, monkeypatch, rep, code):
    import verify.cli.check as chk
    monkeypatch.setattr(chk, "run_check", lambda *a, **k: rep)
    got, out, err = run(capsys, "check", SINGLE, "--no-simulate")
    assert got == code
    if code:
        assert "check failed" in err and "check failed (exit code 1)" in out
    assert run(capsys, "check", SINGLE, "--no-simulate", "--report-only")[0] == 0
    got, out, _ = run(capsys, "check", SINGLE, "--no-simulate", "--json")
    doc = json.loads(out)
    assert got == code and doc["exit_code"] == code and bool(doc["failures"]) == bool(code)


def test_check_region_label_names_the_radius_used():
    from symbolic.derive import derive
    from symbolic.spec import load_spec
    from verify.theory.gains import Region, default_region
    der = derive(load_spec(SINGLE))
    text = default_region(der, "ball", 2.0).describe(6, 5.0)
    assert "radius 2" in text and "N R = 30" not in text
    assert "N R = 30" in default_region(der).describe(6, 5.0)
    assert "N R" not in Region("box", 10.0, 5.0).describe(6, 5.0)


def test_check_paper_single_exits_1_on_violated_beta(capsys, tmp_path):
    """The issue's case: `check` printed "beta VIOLATED" and exited 0."""
    code, out, err = run(capsys, "check", short(tmp_path))
    assert code == 1
    assert "verdict: beta VIOLATED along the simulated trajectory" in out
    assert "gains.beta = 5: VIOLATED" in err


# -- item 2: refuse undefined phi; warn when a premise fails ----------------------------

@pytest.mark.parametrize("replace, fragment", [
    ({'state = ["rx", "ry"]': 'state = ["rx", "ry", "rz"]'}, "state: rz is used by no cost"),
    ({'cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"': 'cost = "rx**2 - ry**2"'},
     "the cost is not convex"),
    ({'cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"': 'cost = "rx**4 + ry**2"'},
     "not strongly convex"),
])
@pytest.mark.parametrize("command", ["simulate", "check", "fuzz"])
def test_undefined_phi_refused_up_front(capsys, tmp_path, replace, fragment, command):
    spec = short(tmp_path, **replace)
    extra = ["--out", tmp_path / "o"] if command in ("simulate", "fuzz") else []
    code, _, err = run(capsys, command, spec, *extra)
    assert code == 2 and fragment in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("tvswarm: error:")
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_simulate_warns_premise_and_beta_and_writes_trajectory(capsys, tmp_path):
    spec = short(tmp_path, **{'cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"':
                              'cost = "i*((rx - sin(0.2*t))**2 + ry**2)"',   # sigma differs
                              "beta = 5.0": "beta = 0.5"})
    out_dir = tmp_path / "run"
    code, out, err = run(capsys, "simulate", spec, "--out", out_dir)
    assert code == 0
    assert "theorem applies" in out and " NO" in out
    assert "Theorem theoremswarm does not apply" in out
    assert "below the requirement sampled along this run" in out
    # item 5: the recorded trajectory, schema as documented
    d = np.load(out_dir / "trajectory.npz")
    K = d["t"].shape[0]
    assert d["x"].shape == (K, 6, 2) and d["u"].shape == (K, 6, 2) and d["W1"].shape == (K,)
    assert d["x_star"].shape == (K, 2) and int(d["schema"]) == 1
    head, first = (out_dir / "trajectory.csv").read_text().splitlines()[:2]
    assert head == "record,t,agent,x_rx,x_ry,u_rx,u_ry,W,W1,xstar_rx,xstar_ry"
    assert first.startswith("0,0,1,")
    assert f"trajectory: {out_dir / 'trajectory.npz'}" in out


# -- item 5: 3-D plots; item 11: plots say what they skip --------------------------------

def _fake_traj(K, N, m, W1):
    from verify.sim.trajectory import Trajectory
    rng = np.random.default_rng(0)
    x = rng.normal(size=(K, N, m))
    z = np.zeros(K)
    return Trajectory(t=np.linspace(0, 1, K), x=x, v=np.zeros_like(x), min_distance=z + 1,
                      edges_lost=z, W=z + 1, W1=np.asarray(W1, float), max_phi_l1=z,
                      pi_phi_norm=z, sign_switches=z, edges=z, dynamics=2, R=5.0)


def test_plots_m3_pairs_and_3d_and_notes(tmp_path):
    from verify.report.plots import plot_trajectories, plot_trajectories_3d, plot_series
    from verify.sim.xstar import OptimalTrajectory
    K = 20
    tr = _fake_traj(K, 12, 3, np.r_[np.ones(K - 3), np.zeros(3)])
    opt = OptimalTrajectory(tr.t, np.zeros((K, 3)), np.zeros((K, 3)), "closed form")
    notes: list[str] = []
    plot_trajectories(tr, opt, "t", tmp_path / "traj.png", ("a", "b", "c"), notes)
    plot_trajectories_3d(tr, opt, "t", tmp_path / "traj3d.png", ("a", "b", "c"), notes)
    plot_series(tr.t, {"W1": tr.W1}, "t", "v", tmp_path / "lyapunov.png", log=True, notes=notes)
    assert (tmp_path / "traj.png").stat().st_size > 0 and (tmp_path / "traj3d.png").stat().st_size > 0
    assert any("agent legend" in n for n in notes)
    assert any("W1 <= 0 at 3 of 20 records" in n for n in notes)
    import matplotlib.image as mpimg
    h, w = mpimg.imread(tmp_path / "traj.png").shape[:2]
    assert w > 2 * h          # three coordinate-pair panels side by side


# -- item 11: fuzz says what it skips -----------------------------------------------------

def test_fuzz_lists_skipped_properties():
    from verify.cli.fuzz import skipped
    from verify.testing.properties.results import PropertyResult

    class O:
        def __init__(self, results):
            self.results = results

    class F:
        memo = {1: O({"center_tracks_optimum": PropertyResult(
            "center_tracks_optimum", "theoremswarm", None, np.nan, np.nan,
            "premise fails: grad f_i is not sigma x + g_i(t)")}), 2: O({})}

    assert skipped(F()) == ["skipped: center_tracks_optimum on 1 of 2 runs: premise fails: "
                            "grad f_i is not sigma x + g_i(t)"]


# -- item 6: the Python API ------------------------------------------------------------

def test_api_doctests():
    import symbolic.api
    import verify.cli.check
    for mod in (symbolic.api, verify.cli.check):
        res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert res.attempted > 0 and res.failed == 0, mod.__name__


def test_api_exports_and_plain_matrices():
    import sympy as sp
    import symbolic
    for name in ("load_spec", "derive", "agent_matrices", "symbolic_index_terms",
                 "NumericTerms", "latex", "render_latex"):
        assert name in symbolic.__all__ and callable(getattr(symbolic, name))
    der = symbolic.derive(symbolic.load_spec(ROOT / "examples/paper_double.toml"))
    T = symbolic.agent_matrices(der, 3)
    assert isinstance(T.phi, sp.ImmutableMatrix) and isinstance(T.S, sp.ImmutableMatrix)
    num = symbolic.NumericTerms(der).phi(3, 0.5, [0.2, -1.0], [0.1, 0.0])
    got = T.lambdify("phi")(0.2, -1.0, 0.1, 0.0, 0.5)
    assert np.allclose(got, num, rtol=1e-12, atol=1e-12)
    S = symbolic.symbolic_index_terms(der.problem)
    assert symbolic.AGENT_INDEX in S.phi.free_symbols
    assert sp.simplify(S.phi.xreplace({symbolic.AGENT_INDEX: 3}) - T.phi) == sp.zeros(2, 1)


def test_latex_readable_products(capsys):
    code, out, _ = run(capsys, "derive", SINGLE, "--format", "latex")
    assert code == 0 and "r_{x}" in out and " rx" not in out and "{rx}" not in out


def test_simulate_returns_a_trajectory():
    from verify.sim import Trajectory, simulate
    tr = simulate(SINGLE, t_end=0.5, dt=1e-3)
    assert isinstance(tr, Trajectory) and tr.ok and tr.x.shape[1:] == (6, 2)


def test_check_has_a_default_time_budget(monkeypatch, capsys):
    """`check` always ends (issue 17, finding 10): the proof steps run under a default
    budget of DEFAULT_BUDGET seconds, `--budget 0` lifts it, a negative one is exit 2."""
    import verify.cli.check as cc
    seen = {}

    def fake_run_check(problem, **kw):
        seen["budget"] = kw["budget"]
        raise KeyboardInterrupt      # stop before any work; main() maps it to 130
    monkeypatch.setattr(cc, "run_check", fake_run_check)
    assert main(["check", str(SINGLE), "--no-simulate", "--no-checks"]) == 130
    assert seen["budget"] == cc.DEFAULT_BUDGET
    assert main(["check", str(SINGLE), "--no-simulate", "--no-checks", "--budget", "0"]) == 130
    assert seen["budget"] is None
    capsys.readouterr()
    assert main(["check", str(SINGLE), "--budget", "-1"]) == 2
    assert "--budget" in capsys.readouterr().err
