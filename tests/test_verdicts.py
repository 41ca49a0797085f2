"""Verdicts (docs/explanation/verdicts.md): never a false "proved", a budget that is a wall, a
refutation only of what the paper's statement, read literally, excludes.  Each test
is built from a spec of this file with the defect it guards against."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.theory.check_report import run_check
from verify.theory.proofs.double_energy import lambda2, lambdaN, lap_eigs
from verify.theory.proofs.graphs import complete_graph, path_graph

DOUBLE9 = """
name = "nine_double"
dynamics = "double"
agents = 9
state = ["x"]
cost = "(x - i/3 - sin(t))**2"

[gains]
alpha = 1.0
beta = 3.0

[swarm]
radius = 6.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 1.0
dt = 1.0e-3
positions = [[0.0], [0.6], [1.2], [1.8], [2.4], [3.0], [3.6], [4.2], [4.8]]
"""


@pytest.mark.parametrize("N", range(2, 14))
def test_laplacian_eigenvalues_are_exact_real_and_sorted(N):
    """The eigenvalues behind λ₂(L) come from the real roots of the characteristic
    polynomial (N ≥ 5 gave radicals with complex intermediates, and sorting them raised
    "Cannot convert complex to float")."""
    for G in (path_graph(N), complete_graph(N)):
        ev = lap_eigs(G)
        assert len(ev) == N and all(z.is_real for z in ev)
        vals = [float(sp.N(z, 30)) for z in ev]
        assert vals == sorted(vals)
        ref = np.linalg.eigvalsh(np.array(G.L.tolist(), dtype=float))
        assert np.allclose(vals, ref, atol=1e-12)
        assert lambda2(G) == ev[1] and lambdaN(G) == ev[-1]
    # the path graph's λ₂ = 2 − 2cos(π/N), exactly
    assert sp.N(lambda2(path_graph(N)) - (2 - 2 * sp.cos(sp.pi / N)), 40) == 0 or \
        abs(float(sp.N(lambda2(path_graph(N)) - (2 - 2 * sp.cos(sp.pi / N)), 40))) < 1e-30


@pytest.fixture(scope="module")
def double9_no_run():
    """The check of DOUBLE9 without a run or a certificate (shared by two tests)."""
    p = parse_spec(DOUBLE9)
    return run_check(p, der=derive(p), simulate=False, certify=False, budget=120.0)


def test_double_integrator_with_nine_agents_is_checked_without_a_crash(double9_no_run):
    """A 9-agent double integrator reaches the sgnnorm steps: a verdict for T2.sgn3, not
    a traceback."""
    rep = double9_no_run
    by_id = {c.id: c for c in rep.claims}
    assert "T2.sgn3" in by_id
    assert by_id["T2.sgn3"].verdict in ("proved", "checked", "numerical", "not established",
                                        "refuted")
    assert "Cannot convert complex" not in by_id["T2.sgn3"].evidence


# ---------------------------------------------------------------------------
# item 6: check as a CI gate (--fail-on)
# ---------------------------------------------------------------------------

def _check(capsys, *argv):
    from verify.cli import main
    code = main(["check", *map(str, argv), "--json", "--budget", "120"])
    import json
    return code, json.loads(capsys.readouterr().out)


def test_fail_on_gate_passes_corrected_typos_and_fails_a_low_beta(capsys, tmp_path):
    """A double-integrator spec of the paper's form: its refuted-as-printed steps all
    hold under their stated corrections, so the default gate passes it; the same spec
    with β far below the sampled requirement fails the gate ("gains"); the strict gate
    ("corrected") fails on the typos; --fail-on none never fails."""
    from pathlib import Path
    base = (Path(__file__).resolve().parents[1] / "examples" / "paper_double.toml").read_text()
    ok = tmp_path / "ok.toml"
    ok.write_text(base.replace("t_end = ", "t_end = 2.0\n# was: t_end = ", 1))
    import re
    from symbolic.spec import load_spec
    from verify.cli.check import DEFAULT_FAIL_ON, failures, parse_fail_on
    from verify.theory.check_report import run_check
    # the gates on one report (the gate is a pure function of the report,
    # verify.cli.check.failures; the CLI's exit code is that list's emptiness, run
    # end to end below on the low-beta spec)
    rep = run_check(load_spec(ok), budget=120)
    assert DEFAULT_FAIL_ON == ("gains", "conclusions", "steps")
    assert failures(rep) == [], failures(rep)
    if any(c.verdict == "refuted" for c in rep.claims):   # the paper's typos are there
        assert any("holds if corrected" in f for f in failures(rep, ("corrected",)))
    assert parse_fail_on("none") == ()
    low = tmp_path / "low.toml"
    low.write_text(re.sub(r"(?m)^beta = .*$", "beta = 0.01", ok.read_text(), count=1))
    code, doc = _check(capsys, low)
    assert code == 1 and doc["exit_code"] == 1
    assert doc["fail_on"] == ["gains", "conclusions", "steps"]
    assert any(f.startswith("gains.beta") for f in doc["failures"])


def test_fail_on_names_a_bad_value(capsys, tmp_path):
    from verify.cli import main
    spec = tmp_path / "s.toml"
    spec.write_text(DOUBLE9)
    assert main(["check", str(spec), "--fail-on", "gainz"]) == 2
    err = capsys.readouterr().err
    assert "--fail-on" in err and "'gainz'" in err and "Traceback" not in err


# ---------------------------------------------------------------------------
# item 8: small ones
# ---------------------------------------------------------------------------

def test_adaptive_with_zero_rate_is_refused_with_the_reason():
    from symbolic.law import LawError, make_law
    with pytest.raises(LawError) as err:
        make_law(["pairwise", "adaptive"], gamma=0.0)
    assert err.value.args[0] == "law.gamma" or "law.gamma" in str(err.value)
    assert "never adapt" in str(err.value)
    assert make_law(["pairwise", "adaptive"], gamma=0.5).gamma == 0.5


def test_no_run_says_why(tmp_path, double9_no_run):
    """Without --no-simulate, the gain claim never blames the flag."""
    p = parse_spec(DOUBLE9)
    gain = {c.id: c for c in double9_no_run.claims}["T2.H.gain"]
    assert "--no-simulate" in gain.evidence
    rep = run_check(p, der=derive(p), simulate=True, certify=False, budget=0.001)
    gain = {c.id: c for c in rep.claims}["T2.H.gain"]
    assert "--no-simulate" not in gain.evidence


def test_disconnected_start_is_bad_input_for_check_as_for_compare(capsys, tmp_path):
    """docs/reference/errors.md, "Start-state errors" (exit 2): check agrees with simulate and compare."""
    from verify.cli import main
    far = DOUBLE9.replace("[4.2], [4.8]]", "[4.2], [40.0]]")
    spec = tmp_path / "far.toml"
    spec.write_text(far)
    for argv in (["check", str(spec), "--budget", "30"],
                 ["compare", str(spec), "--laws", "paper", "--out", str(tmp_path / "c")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "disconnected" in err and "Traceback" not in err, err
# issue 27 item 1: "W ≥ 0" is never proved from a potential that is negative somewhere
# ---------------------------------------------------------------------------

# the default barrier's potential of non-initial pairs (V' = (r − d)(R − r)²/r², V(d) = 0),
# written out: it meets every printed item of Definition defswarm
_P = "{r}**2/2 - (2*R + d)*{r} + (R**2 + 2*d*R)*log({r}) + d*R**2/{r}"
OTHER_OK = _P.format(r="r") + " - (" + _P.format(r="d") + ")"

SWARM_SPEC = """
name = "{name}"
dynamics = "{dyn}"
agents = {N}
state = {state}
cost = "{cost}"

[gains]
alpha = 1.0
beta = 4.0
{tau}

[swarm]
radius = {R}
spacing = {d}

[swarm.potential]
initial = "{initial}"
other = "{other}"

[simulation]
t_end = 1.0
dt = 1.0e-3
"""


def swarm_spec(initial, other=OTHER_OK, dyn="single", N=5, m=2, R=4.0, d=0.8, name="v"):
    state = '["x"]' if m == 1 else '["x", "y"]'
    cost = "(x - i)**2" if m == 1 else "(x - i)**2 + (y - cos(t))**2"
    return parse_spec(SWARM_SPEC.format(name=name, dyn=dyn, N=N, state=state, cost=cost, R=R,
                                        d=d, initial=initial, other=other,
                                        tau="tau = 1.0" if dyn == "single" else ""))


BARRIER_I = "(r - d)**2/(r*(R - r))"


def _W_at(problem, cx) -> sp.Expr:
    """Σ_{i<j} V(‖x_i − x_j‖) at the counterexample's positions, from the spec's own
    potential (V_ii = c = 0), computed here independently of the proof model."""
    from fractions import Fraction

    from symbolic.potential import potential_terms
    pt = potential_terms(problem)
    vals = dict(cx.values)
    N, m = cx.N, cx.m
    x = [[sp.Rational(Fraction(vals[f"x{i + 1}_{k + 1}"])) for k in range(m)] for i in range(N)]
    return sum(pt.V_initial.subs(pt.r, sp.sqrt(sum((x[i][k] - x[j][k]) ** 2 for k in range(m))))
               for i in range(N) for j in range(i + 1, N))


@pytest.mark.parametrize("dyn, builder", [("single", "single.W_nonneg"),
                                          ("double", "double.W_nonneg")])
def test_W_nonneg_is_refuted_when_the_potential_is_negative_at_d(dyn, builder):
    """Theorem theoremswarm (and theoremswarmdouble) starts from "W ≥ 0", a sum of V_ij
    that are ≥ 0 by Definition defswarm ("a differentiable nonnegative function").  Here
    V(d) = −1/40 < 0 and every other printed item holds: the certificate's premise V ≥ 0
    is decided for the spec's own potential, fails, and a configuration with W < 0 (a
    polygon at the spacing where V < 0) refutes the step — before, it was "proved (the
    spec: all 5 agents)"."""
    from symbolic.defswarm import nonnegative
    from symbolic.potential import potential_terms
    from verify.theory.proofs.checks import recheck
    from verify.theory.proofs.claims import REFUTED
    from verify.theory.proofs.engine import check_step
    p = swarm_spec(BARRIER_I + " - 1/40", dyn=dyn)
    der = derive(p)
    res = check_step(builder, der)
    assert res.verdict == REFUTED, res.evidence
    assert "premise V ≥ 0 (defswarm) fails" in res.evidence
    cx = res.counterexample
    assert cx is not None and recheck(cx, der)[2]
    assert sp.N(_W_at(p, cx), 30) < 0           # W < 0, independently of the proof model
    # the premise itself, decided exactly, with a distance where V < 0
    pt = potential_terms(p)
    ok, _, detail, witness = nonnegative(pt.V_initial, pt.dV_initial, pt.r, pt.R)
    assert ok is False and witness is not None
    assert pt.V_initial.subs(pt.r, witness) < 0
    # the same spec with V ≥ 0 (the barrier itself): proved, as before
    good = check_step(builder, derive(swarm_spec(BARRIER_I, dyn=dyn, name="ok")))
    assert good.verdict == "proved" and "reduced to known inequalities" in good.evidence


def test_W_bound_is_never_proved_when_the_premise_fails_without_a_configuration():
    """The proof model evaluates every pair with the initial-pair potential, so a
    potential of *non-initial* pairs with V(d) < 0 breaks the premise V ≥ 0 of
    "W ≥ 0" and of "V_ij ≤ W(0) − Nc/2" (Theorem theoremswarm) without a configuration
    the model can show: "not established", naming the failed premise — never proved."""
    from verify.theory.proofs.claims import NOT_ESTABLISHED
    from verify.theory.proofs.engine import check_step
    der = derive(swarm_spec(BARRIER_I, OTHER_OK + " - 1/40", N=3))
    for builder in ("single.W_nonneg", "single.V_bounded"):
        res = check_step(builder, der)
        assert res.verdict == NOT_ESTABLISHED, (builder, res.verdict, res.evidence)
        assert "premise V ≥ 0 (defswarm) fails" in res.evidence
        assert "other pairs" in res.evidence and res.counterexample is None


def test_W_nonneg_is_not_proved_when_V_nonneg_is_only_sampled():
    """V' with a sqrt (the potential meets Definition defswarm, but V ≥ 0 is decided on
    samples only): the certificate of "W ≥ 0" is not used, the step is at best
    numerical, and the evidence says which premise was not decided."""
    from verify.theory.proofs.claims import NUMERICAL
    from verify.theory.proofs.engine import check_step
    der = derive(swarm_spec("(r - d)**2*(1/r + 1 - sqrt(1 - r/R))", N=4, name="sq"))
    res = check_step("single.W_nonneg", der)
    assert res.verdict == NUMERICAL, (res.verdict, res.evidence)
    assert "premise V ≥ 0 (defswarm) is not decided" in res.evidence


def test_W_nonneg_generic_verdict_is_unchanged():
    """On the generic model V_ij is undefined and V ≥ 0 is the hypothesis defswarm
    itself: the certificate stands (checked for N ≤ 4, m ≤ 2, as before)."""
    from verify.theory.proofs.checks import run_check
    from verify.theory.proofs.claims import CHECKED
    from verify.theory.proofs.engine import generic_ctx
    res = run_check(generic_ctx(), "single.W_nonneg", {})
    assert res.verdict == CHECKED and "reduced to known inequalities" in res.evidence
    assert "premise" not in res.evidence


# ---------------------------------------------------------------------------
# issue 27 item 5: defswarm item 1 read literally ("a unique minimum" = the unique
# global minimum); the stricter "monotone on each side of d" is labelled, not refuted
# ---------------------------------------------------------------------------

# V ≥ 0, V(d) = 0 its unique global minimum, and a second, higher local minimum near
# r = 3.34 in (d, R): V' changes sign three times in (0, R)
TWO_MINIMA = "(r - d)**2*((r - 3.5)**2 + 0.25)/(r*(R - r))"


def test_a_second_higher_local_minimum_does_not_refute_defswarm():
    """Definition defswarm item 1 ("V_ij = V_ji has a unique minimum in ‖x_i − x_j‖ =
    d_ij"), read literally, asks V(r) > V(d) for r ≠ d: a second, higher local minimum
    is allowed.  The item holds exactly (critical points by exact real-root isolation)
    and says which reading it used; the stricter reading (V monotone on each side of d)
    is reported as failing, in the detail only — before, item 1 was "FAILS" and the
    hypothesis "refuted (definition as printed)"."""
    from symbolic.assumptions import check_assumptions
    from symbolic.defswarm import GLOBAL_READING, STRICT_READING, items
    from symbolic.potential import potential_terms
    from verify.theory.proofs.claims import PROVED, REFUTED
    from verify.theory.proofs.engine import check_defswarm
    p = swarm_spec(TWO_MINIMA, R=5.0, d=1.0)
    pt = potential_terms(p)
    one = next(i for i in items(pt) if i.pair == "initial" and i.item == "1")
    assert one.holds is True and one.method == "exact" and one.printed
    assert GLOBAL_READING in one.detail
    assert f"{STRICT_READING}: fails" in one.detail
    assert "other local minimum at r ≈ 3.34" in one.detail
    res = check_defswarm(pt)
    assert res.verdict == PROVED and res.verdict != REFUTED, res.evidence
    table = next(v for v in check_assumptions(derive(p)).verdicts if v.label == "defswarm")
    assert table.holds is True


@pytest.mark.parametrize("initial, why", [
    # the second local minimum lies below V(d) (V stays ≥ 0: V(d) = 1/10)
    ("(r - d)**2*((r - 3.5)**2 - 0.05)/(r*(R - r)) + 0.1", "< V(d)"),
    # the two minima are equal: the minimum at d is not unique
    ("(r - d)**2*(r - 3.5)**2/(r*(R - r))", "= V(d)"),
])
def test_what_the_printed_item_excludes_is_still_refuted(initial, why):
    """A local minimum at or below V(d) is what item 1 of Definition defswarm, read
    literally, excludes: still "refuted (definition as printed)", exactly."""
    from symbolic.defswarm import items
    from symbolic.potential import potential_terms
    from verify.theory.proofs.claims import REFUTED
    from verify.theory.proofs.engine import check_defswarm
    pt = potential_terms(swarm_spec(initial, R=5.0, d=1.0))
    one = next(i for i in items(pt) if i.pair == "initial" and i.item == "1")
    assert one.holds is False and one.method == "exact" and why in one.detail
    assert check_defswarm(pt).verdict == REFUTED


def test_a_sampled_stricter_failure_is_not_a_refutation():
    """When V' is not rational (a sqrt: sampled, not exact), V'(r)(r − d) ≤ 0 at a sample
    point only breaks the stricter reading; item 1 of Definition defswarm as printed is
    then undecided (sampled), not FAILS."""
    from symbolic.defswarm import STRICT_READING, unique_minimum
    r = sp.Symbol("r", positive=True)
    R, d = sp.Integer(5), sp.Integer(1)
    V = (r - d) ** 2 * ((r - sp.Rational(7, 2)) ** 2 + sp.Rational(1, 4)) / (r * sp.sqrt(R - r))
    holds, method, detail = unique_minimum(V, sp.diff(V, r), r, R, d)
    assert holds is None and method == "sampled"
    assert f"{STRICT_READING}: fails (sampled" in detail


# ---------------------------------------------------------------------------
# item 7: certified numbers a user can tune with
# ---------------------------------------------------------------------------

def _tracking(dyn: str) -> str:
    """A quadratic tracking spec of this file (identical Hessians, so the theorems'
    class), started near the optimum: the Remark's region N R is far wider than the run."""
    return f"""
name = "tune_{dyn}"
dynamics = "{dyn}"
agents = 4
state = ["x", "y"]
cost = "(x - i*cos(t/3)/2)**2 + (y + i*sin(t/2)/4)**2"

[gains]
alpha = 4.0
beta = 30.0
{'tau = 1.0' if dyn == 'single' else ''}

[swarm]
radius = 4.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 3.0
dt = 1.0e-3
positions = [[0.2, 0.0], [1.0, 0.1], [0.6, 0.8], [1.4, 0.9]]
"""


def test_run_envelope_is_the_largest_offset_from_the_optimum():
    """run_envelope: max over samples and agents of |x_i(t) − x*(t)|_∞ (and of the
    velocities from v*(t)), x*(t) the closed form of the assumption checks."""
    from symbolic.assumptions import check_assumptions
    from verify.theory.gains import envelope_region, run_envelope
    p = parse_spec(_tracking("double"))
    der = derive(p)
    rep = check_assumptions(der)
    t = np.linspace(0.0, 3.0, 31)
    idx = np.arange(1, 5)                                    # agents i = 1..4
    xs = np.stack([np.mean(idx) * np.cos(t / 3) / 2, -np.mean(idx) * np.sin(t / 2) / 4], -1)
    vs = np.stack([-np.mean(idx) * np.sin(t / 3) / 6, -np.mean(idx) * np.cos(t / 2) / 8], -1)
    off = np.zeros((t.size, 4, 2))
    off[7, 2, 1] = -0.75                                     # the largest position offset
    voff = np.zeros_like(off)
    voff[20, 0, 0] = 0.3
    env = run_envelope(der, rep, t, xs[:, None, :] + off, vs[:, None, :] + voff)
    assert env.kind == "ball" and env.samples == 31
    assert env.radius == pytest.approx(0.75, abs=1e-9)
    assert env.v_radius == pytest.approx(0.3, abs=1e-9)
    reg = envelope_region(env, 2.0)
    assert reg.radius == pytest.approx(1.5) and reg.v_radius == pytest.approx(0.6)
    assert "envelope" in reg.describe(4, 4.0) and "invariant" in reg.describe(4, 4.0)
    # without the closed form x*(t) (checks skipped) the envelope is the box |x_k|
    from symbolic.assumptions import skipped_report
    env = run_envelope(der, skipped_report(der), t, xs[:, None, :] + off, None)
    assert env.kind == "box" and env.v_radius == 0.0
    assert env.radius == pytest.approx(np.max(np.abs(xs[:, None, :] + off)))


def test_gap_note_names_the_region_or_the_bound():
    from verify.theory.gains import Bound, Region, _gap_note
    region = Region("ball", 16.0, 4.0)
    assert _gap_note(Bound(50.0, 40.0, 1, 0.0, True), 10.0, region, None) is None
    region_gap = _gap_note(Bound(500.0, 300.0, 1, 0.0, True), 10.0, region, None)
    assert "the region's" in region_gap and "missing fact" in region_gap
    loose = _gap_note(Bound(500.0, 20.0, 1, 0.0, True), 10.0, region, None)
    assert "looseness" in loose and "missing fact" not in loose


@pytest.mark.parametrize("dyn", ["single", "double"])
def test_certified_beta_over_the_run_envelope_is_within_ten_times_the_sampled(dyn):
    """Over the Remark's region (N R) the certificate is > 10 x the sampled requirement,
    and the witness shows the region, not the bound, forces it; the report says so and
    certifies β again over the run's envelope: that number bounds every sample of the
    run (the run lies inside the region it is certified over) and is within 10 x."""
    p = parse_spec(_tracking(dyn))
    rep = run_check(p, der=derive(p), simulate=True, budget=300.0)
    g = rep.gains
    assert g is not None and g.sampled is not None and g.certified is not None
    assert g.certified.upper >= g.sampled * (1 - 1e-9)     # the run is inside N R too
    assert g.certified.upper > 10 * g.sampled, "the premise: a region far wider than the run"
    note = next(n for n in g.notes if n.startswith("certified / sampled"))
    assert ("the region's" in note) == (g.certified.attained > 10 * g.sampled)
    c = g.run_certified
    assert c is not None and "envelope" in g.run_region
    assert g.sampled <= c.upper * (1 + 1e-9)
    assert c.upper <= 10 * g.sampled
    assert g.to_dict()["required_certified_run_envelope"]["upper"] == c.upper
    assert "certified over the run's envelope" in g.to_text()


def test_region_run_on_the_command_line(capsys, tmp_path):
    from verify.cli import main
    spec = tmp_path / "s.toml"
    spec.write_text(_tracking("double"))
    code, doc = _check(capsys, spec, "--region", "run:1.5", "--fail-on", "none")
    assert code == 0
    g = doc["gains"]
    assert "1.5 x the simulated run's envelope" in g["region"]
    assert g["required_sampled"] <= g["required_certified"]["upper"] * (1 + 1e-9)
    assert g["required_certified_run_envelope"] is None      # the region is the envelope
    for argv, what in ((["--region", "run", "--no-simulate"], "--no-simulate"),
                       (["--region", "run:0.5"], "must be >= 1"),
                       (["--region", "run", "--v-radius", "2"], "--v-radius"),
                       (["--region", "ring"], "run[:FACTOR]")):
        assert main(["check", str(spec), *argv]) == 2
        err = capsys.readouterr().err
        assert what in err and "Traceback" not in err
