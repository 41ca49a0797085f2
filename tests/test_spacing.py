"""Issue 13, item 2: per-pair spacings d_ij from ``[swarm] spacing`` (a scalar or a
symmetric N x N table) or ``[swarm] formation`` (d_ij = |c_i - c_j|): the loader's
errors, the round trip, Definition defswarm per distinct d_ij, the metrics and report
with d_ij, the NumPy reference with per-pair spacings, and examples/hexagon_single.toml."""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings

from symbolic.assumptions import check_assumptions
from symbolic.derive import derive
from symbolic.spacing import DIGITS, distinct, pairs_of
from symbolic.spec import SpecError, dump_spec, load_spec, parse_spec
from verify.cli import main
from verify.sim.metrics import FORMATION_TOL, formation_deviation, law_metrics
from verify.sim.trajectory import Trajectory
from verify.testing.strategies import formation_problems, formations

ROOT = Path(__file__).resolve().parents[1]

BASE = """
name = "pairs"
dynamics = "single"
agents = {N}
state = ["rx", "ry"]
cost = "(rx - sin(0.2*t))**2 + (ry - cos(0.2*t))**2"

[gains]
alpha = 2.0
beta = 1.0
tau = 1.0

[swarm]
radius = 3.0
{swarm}
"""

TABLE3 = "spacing = [[0, 1.0, 2.0], [1.0, 0, 1.5], [2.0, 1.5, 0]]"


def spec(swarm: str, N: int = 3):
    return parse_spec(BASE.format(N=N, swarm=swarm))


def error(swarm: str, N: int = 3) -> SpecError:
    with pytest.raises(SpecError) as exc:
        spec(swarm, N)
    return exc.value


# ---------------------------------------------------------------------------
# the loader
# ---------------------------------------------------------------------------


def test_scalar_table_and_formation_fill_the_swarm():
    s = spec("spacing = 0.5").swarm
    assert (s.d, s.pairs, s.formation, s.uniform) == (0.5, None, None, True)
    t = spec(TABLE3).swarm
    assert t.pairs == ((0.0, 1.0, 2.0), (1.0, 0.0, 1.5), (2.0, 1.5, 0.0))
    assert t.d == 1.0 and not t.uniform and t.d_ij(1, 3) == 2.0 and t.d_ij(3, 2) == 1.5
    assert t.spacing_matrix(3) == t.pairs
    f = spec("formation = [[0, 0], [1, 0], [0, 2]]").swarm
    assert f.formation == ((0.0, 0.0), (1.0, 0.0), (0.0, 2.0))
    assert f.d_ij(1, 2) == 1.0 and f.d_ij(1, 3) == 2.0
    assert f.d_ij(2, 3) == float(f"{math.sqrt(5):.{DIGITS}g}") and f.d == 1.0
    # a table of equal d_ij is uniform (the scalar's meaning), and keeps its table
    u = spec("spacing = [[0, 1, 1], [1, 0, 1], [1, 1, 0]]").swarm
    assert u.uniform and u.pairs is not None and u.spacing_matrix(3) == u.pairs


@pytest.mark.parametrize("swarm, key, words", [
    ("spacing = [[0, 1.0], [1.0, 0]]", "swarm.spacing", "3 rows"),
    ("spacing = [[0, 1.0, 2.0], [1.0, 0], [2.0, 1.5, 0]]", "swarm.spacing[1]", "3 numbers"),
    ("spacing = [[0, 1.0, 2.0], [1.0, 0, 1.5], [2.0, 1.4, 0]]", "swarm.spacing[2][1]",
     "symmetric"),
    ("spacing = [[0.1, 1.0, 2.0], [1.0, 0, 1.5], [2.0, 1.5, 0]]", "swarm.spacing[0][0]",
     "diagonal must be 0"),
    ("spacing = [[0, 1.0, 3.0], [1.0, 0, 1.5], [3.0, 1.5, 0]]", "swarm.spacing[0][2]",
     "d_1,3 = 3 must be smaller than swarm.radius"),
    ("spacing = [[0, 1.0, 2.0], [1.0, 0, -1.5], [2.0, -1.5, 0]]", "swarm.spacing[1][2]",
     "d_2,3 = -1.5 must be > 0"),
    ("spacing = [[0, 1.0, 2.0], [1.0, 0, 0], [2.0, 0, 0]]", "swarm.spacing[1][2]",
     "must be > 0"),
    ("spacing = [[0, inf, 2.0], [inf, 0, 1.5], [2.0, 1.5, 0]]", "swarm.spacing[0][1]",
     "finite"),
    ("spacing = [[0, nan, 2.0], [nan, 0, 1.5], [2.0, 1.5, 0]]", "swarm.spacing[0][1]",
     "finite"),
    ("spacing = [[0, 1.0, true], [1.0, 0, 1.5], [2.0, 1.5, 0]]", "swarm.spacing[0][2]",
     "finite number"),
    ("spacing = \"far\"", "swarm.spacing", "number or an N x N table"),
    ("spacing = 3.0", "swarm.spacing", "smaller than swarm.radius"),
    ("spacing = 0.0", "swarm.spacing", "> 0"),
    ("spacing = inf", "swarm.spacing", "finite"),
    ("radius = 3.0", "swarm.spacing", "missing"),
    ("formation = [[0, 0], [1, 0]]", "swarm.formation", "3 rows"),
    ("formation = [[0, 0], [1, 0], [0]]", "swarm.formation[2]", "2 coordinates"),
    ("formation = [[0, 0], [1, 0], [0, 0]]", "swarm.formation[2]",
     "agents 1 and 3 have the same reference position"),
    ("formation = [[0, 0], [1, 0], [0, 3.5]]", "swarm.formation[2]",
     "agents 1 and 3: d_ij = 3.5 >= R = 3"),
    ("formation = [[0, 0], [1, 0], [0, nan]]", "swarm.formation[2][1]", "finite"),
    ("spacing = 0.5\nformation = [[0, 0], [1, 0], [0, 1]]", "swarm.formation",
     "not both"),
])
def test_errors_name_the_key(swarm, key, words):
    if swarm.startswith("radius"):
        exc = error("")
    else:
        exc = error(swarm)
    assert exc.key == key and words in str(exc), str(exc)
    assert str(exc).startswith(key + ":")


def test_the_cli_exits_2_naming_the_key(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.format(N=3, swarm="formation = [[0, 0], [1, 0], [1, 0]]"))
    assert main(["derive", str(path)]) == 2
    err = capsys.readouterr().err
    assert "swarm.formation[2]: agents 2 and 3 have the same reference position" in err


# ---------------------------------------------------------------------------
# the writer
# ---------------------------------------------------------------------------


def assert_round_trip(p):
    text = dump_spec(p)
    q = parse_spec(text)
    assert q == p and dump_spec(q) == text
    return text


def test_round_trip_of_a_table_and_a_formation():
    text = assert_round_trip(spec(TABLE3))
    assert "spacing = [\n    [0.0, 1.0, 2.0]," in text and "formation" not in text
    text = assert_round_trip(spec("formation = [[0, 0], [1, 0], [0, 2]]"))
    assert "formation = [\n    [0.0, 0.0]," in text and "spacing" not in text
    assert "spacing = 0.5\n" in assert_round_trip(spec("spacing = 0.5"))


@settings(max_examples=25, deadline=None)
@given(p=formation_problems(N=4, m=2))
def test_round_trip_of_drawn_formations(p):
    assert p.swarm.formation is not None and p.swarm.pairs is not None
    assert_round_trip(p)


@settings(max_examples=25, deadline=None)
@given(pos=formations(5, 3, 2.0))
def test_drawn_formations_are_valid(pos):
    c = np.array(pos)
    dist = np.linalg.norm(c[:, None] - c[None], axis=-1)[~np.eye(5, dtype=bool)]
    assert dist.min() > 0 and dist.max() < 2.0
    rows = ", ".join("[" + ", ".join(repr(v) for v in row) + "]" for row in pos)
    text = BASE.format(N=5, swarm=f"formation = [{rows}]").replace('"rx", "ry"',
                                                                   '"rx", "ry", "rz"')
    text = text.replace("radius = 3.0", "radius = 2.0")
    assert parse_spec(text).swarm.formation == pos


# ---------------------------------------------------------------------------
# Definition defswarm per pair
# ---------------------------------------------------------------------------

# initial pairs: the barrier minus (d - 1)(d - 3/2) r, which is the barrier for d = 1 and
# d = 3/2 and has V(d) < 0 for d = 2; other pairs: the default barrier's V_other
BAD_FOR_D2 = """
[swarm.potential]
initial = "(r - d)**2/(r*(R - r)) - (d - 1)*(d - 1.5)*r"
other = "r**2/2 - (2*R + d)*r + (R**2 + 2*d*R)*log(r) + d*R**2/r - (d**2/2 - (2*R + d)*d + (R**2 + 2*d*R)*log(d) + R**2)"
"""


def test_defswarm_is_checked_for_each_distinct_spacing():
    der = derive(spec(TABLE3))
    rep = check_assumptions(der)
    labels = {v.label for v in rep.verdicts}
    for d in ("1", "1.5", "2"):
        assert {f"defswarm 1 initial d={d}", f"defswarm 2 other d={d}"} <= labels
    one = next(v for v in rep.verdicts if v.label == "defswarm 1 initial d=1.5")
    assert "pairs (2, 3)" in one.detail and one.holds
    summary = next(v for v in rep.verdicts if v.label == "defswarm")
    assert summary.holds and "3 distinct d_ij (1, 1.5, 2)" in summary.detail


def test_a_failing_spacing_names_its_pairs_and_value():
    der = derive(spec(TABLE3 + BAD_FOR_D2))
    rep = check_assumptions(der)
    by = {v.label: v for v in rep.verdicts}
    assert all(by[f"defswarm {k} {pair} d={d}"].holds is True for k in ("1", "2", "4")
               for pair in ("initial", "other") for d in ("1", "1.5"))
    assert by["defswarm 1 initial d=2"].holds is False
    summary = by["defswarm"]
    assert summary.holds is False
    assert "d_ij = 2 (pairs (1, 3)): initial pairs item 1" in summary.detail
    assert "d_ij = 1 " not in summary.detail and "d_ij = 1.5" not in summary.detail
    from verify.theory.proofs.claims import REFUTED
    from verify.theory.proofs.engine import check_defswarm, per_spacing_check
    res = per_spacing_check(der, check_defswarm)
    assert res.verdict == REFUTED and "d_ij = 2 (pairs (1, 3))" in res.evidence


def test_the_proof_model_evaluates_each_pair_at_its_own_spacing():
    import sympy as sp
    from symbolic.potential import potential_terms
    from verify.theory.proofs.model import user_model
    from verify.theory.proofs.points import Point, evaluate, fast_values
    p = spec(TABLE3)
    model = user_model(derive(p))
    pt = {d: potential_terms(p, d) for d in (1.0, 1.5, 2.0)}
    x = ((0, 0), (sp.Rational(3, 2), 0), (0, sp.Rational(5, 4)))
    point = Point({model.x[i][k]: sp.Rational(v) for i in range(3) for k in range(2)
                   for v in (x[i][k],)})
    for (a, b), d in (((0, 1), 1.0), ((0, 2), 2.0), ((1, 2), 1.5)):
        r = sp.sqrt(sum((sp.Rational(x[a][k]) - x[b][k]) ** 2 for k in range(2)))
        want = pt[d].V_initial.subs(pt[d].r, r)
        assert sp.simplify(evaluate(model.V(a, b), model, point) - want) == 0
        fast = fast_values(sp.ImmutableMatrix([model.V(a, b)]), model, point)[0]
        assert abs(float(fast) - float(want)) < 1e-12 * (1 + abs(float(want)))
    # the uniform model keeps one V for every pair
    assert user_model(derive(spec("spacing = 1.0"))).potential.pairs == ()


def test_checks_of_one_concrete_V_are_not_established_for_non_uniform_spacing():
    """single.no_collision takes one concrete V(r) (d = the smallest d_ij) for all
    pairs: not established; an identity in the undefined V_ij (the closed loop's W-dot)
    holds for each pair's own V_ij and stays proved."""
    from verify.theory.proofs.checks import Ctx, run_check
    from verify.theory.proofs.claims import NOT_ESTABLISHED, PROVED
    ctx, uctx = Ctx(derive(spec(TABLE3))), Ctx(derive(spec("spacing = 1.0")))
    res = run_check(ctx, "single.no_collision", {"potential": "model"})
    assert res.verdict == NOT_ESTABLISHED and "non-uniform spacing" in res.evidence
    assert run_check(uctx, "single.no_collision", {"potential": "model"}).verdict == PROVED
    assert run_check(ctx, "single.Wdot_closed_loop", {}).verdict == PROVED
    assert run_check(uctx, "single.Wdot_closed_loop", {}).verdict == PROVED


# ---------------------------------------------------------------------------
# metrics with d_ij
# ---------------------------------------------------------------------------


def _trajectory(t, x):
    K = len(t)
    z = np.zeros(K)
    return Trajectory(t=t, x=x, v=np.zeros_like(x), min_distance=z, edges_lost=z.astype(int),
                      W=z, W1=z, max_phi_l1=z, pi_phi_norm=z, sign_switches=z.astype(int),
                      edges=z.astype(int), steps=K, dt=float(t[1] - t[0]), R=3.0,
                      dynamics=1)


def test_formation_metrics_measure_each_pair_against_its_own_d_ij():
    """The formation of TABLE3 (a triangle with sides 1, 2, 1.5) scaled by 1 + e^-t:
    |r_ij - d_ij| = d_ij e^-t, so mean = 1.5 e^-t and max = 2 e^-t, and the
    formation is reached once 1.5 e^-t <= FORMATION_TOL * d (d = 1)."""
    p = spec(TABLE3)
    der = derive(p)
    a, b = 1.0, 2.0                    # |c1 c2| = 1, |c1 c3| = 2, |c2 c3| = 1.5
    cx = (a ** 2 + b ** 2 - 1.5 ** 2) / (2 * a)
    c = np.array([[0.0, 0.0], [a, 0.0], [cx, math.sqrt(b ** 2 - cx ** 2)]])
    assert math.isclose(np.linalg.norm(c[1] - c[2]), 1.5)
    t = np.linspace(0.0, 0.5, 51)
    x = c[None] * (1.0 + 0.4 * np.exp(-t))[:, None, None]    # longest side 2 * 1.4 < R = 3
    opt = SimpleNamespace(x=np.zeros((len(t), 2)))
    out = law_metrics(der, _trajectory(t, x), opt, t >= 0.375)
    e = 0.4 * np.exp(-t)
    assert out["formation_pairs"] == 3
    np.testing.assert_allclose(out["formation_error_mean"], 1.5 * e, rtol=1e-12)
    np.testing.assert_allclose(out["formation_error"], 2.0 * e, rtol=1e-12)
    assert out["formation_tol"] == FORMATION_TOL * p.swarm.d
    assert out["formation_reached"] is False      # 1.5 * 0.4 e^-0.5 = 0.36 > 0.05
    # the same with the uniform d = 1 would not be this error
    _, mean = formation_deviation(x, np.array([0, 0, 1]), np.array([1, 2, 2]), np.ones(3))
    assert not np.allclose(mean, out["formation_error_mean"])


# ---------------------------------------------------------------------------
# the reference loop and the example
# ---------------------------------------------------------------------------


def test_example_hexagon_loads_with_its_spacings():
    p = load_spec(ROOT / "examples" / "hexagon_single.toml")
    sw = p.swarm
    assert p.N == 7 and sw.formation is not None and sw.R > 2
    c = np.array(sw.formation)
    for i in range(1, 8):
        for j in range(1, 8):
            if i != j:
                assert sw.d_ij(i, j) == pytest.approx(np.linalg.norm(c[i - 1] - c[j - 1]),
                                                      rel=1e-11)
    table = sw.spacing_matrix(7)
    assert distinct(table) == (1.0, float(f"{math.sqrt(3):.{DIGITS}g}"), 2.0)
    assert [len(pairs_of(table, v)) for v in distinct(table)] == [12, 6, 3]
    assert_round_trip(p)
    spec_page = (ROOT / "docs" / "reference" / "spec.md").read_text(encoding="utf-8")
    assert "examples/hexagon_single.toml" in spec_page       # the Formations section


def test_reference_with_a_uniform_table_is_the_scalar_run():
    """spacing = the N x N table of the one d: the per-pair path of the reference
    gives the scalar run's trajectory exactly."""
    from symbolic.numeric import NumericTerms
    from verify.sim.initial import initial_state
    from verify.sim.pair_terms import simulate_pairs_reference
    from verify.sim.reference import simulate_reference
    p = spec("spacing = 1.0")
    der = derive(p)
    x0, _ = initial_state(p)
    nt = NumericTerms(der)
    a = simulate_reference(nt.phi, nt.potential_grad, x0, None, 0.05, 1e-3, 5, 2.0, 1.0, 3.0,
                           "single", nt.grad, None, nt.potential, d=1.0)
    b = simulate_pairs_reference(der, x0, t_end=0.05, dt=1e-3, record_every=5)
    assert a.status == b.status == "ok"
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.W, b.W)


def test_reference_flies_the_hexagon_towards_its_spacings():
    """A short NumPy reference run of examples/hexagon_single.toml with its own d_ij:
    the mean |r_ij - d_ij| of the initial pairs falls (it starts at 0.6)."""
    from verify.sim.initial import initial_state
    from verify.sim.pair_terms import simulate_pairs_reference
    p = load_spec(ROOT / "examples" / "hexagon_single.toml")
    der = derive(p)
    x0, v0 = initial_state(p)
    traj = simulate_pairs_reference(der, x0, t_end=0.2, dt=2e-3, record_every=10)
    assert traj.status == "ok"
    opt = SimpleNamespace(x=np.zeros((len(traj.t), 2)))
    out = law_metrics(der, traj, opt, traj.t >= 0.15)
    e = out["formation_error_mean"]
    assert out["formation_pairs"] == 21
    assert e[0] > 0.5 and e[-1] < 0.25 * e[0]
    assert np.all(np.diff(e[:5]) < 0)


def test_the_c_pipeline_refuses_per_pair_spacings_it_would_ignore():
    from verify.sim.pipeline import PairSpacingError, require_pair_spacing
    p = load_spec(ROOT / "examples" / "hexagon_single.toml")
    compiled_in = SimpleNamespace(lib=SimpleNamespace())
    with pytest.raises(PairSpacingError, match=r"^swarm\.formation: per-pair spacings"):
        require_pair_spacing(compiled_in, p)
    require_pair_spacing(compiled_in, spec("spacing = 1.0"))       # uniform: runs
    runtime = SimpleNamespace(lib=SimpleNamespace(hexagon_single_params_default=object()))
    require_pair_spacing(runtime, p)


def test_report_rows_name_the_spacings():
    from symbolic.render import render_text
    from symbolic.spacing import spacing_text
    p = spec(TABLE3)
    assert spacing_text(p.swarm, 3) == ("d_ij per pair (table): 1 (1 pair), 1.5 (1 pair), "
                                        "2 (1 pair)")
    assert spacing_text(spec("spacing = 0.5").swarm, 3) == "d = 0.5"
    assert re.search(r"R = 3, d_ij per pair \(table\)", render_text(derive(p)))
