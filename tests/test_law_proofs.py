"""Proofs per law (issue 12): `tvswarm check` re-derives the steps of Theorem
theoremswarm for the closed loop of the spec's own law (verify.theory.proofs.laws).

Small specs (N = 3, m = 1) keep this fast; the printed-law outputs of the shipped
examples are compared with the base commit by hand (docs/explanation/laws.md), not here."""

from __future__ import annotations

import pytest

from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.theory.proofs import check_proofs, recheck
from verify.theory.proofs.status import conclusions

SPEC = """
name = "small_{name}"
dynamics = "single"
agents = 3
state = ["rx"]
cost = "{cost}"

[gains]
alpha = 2.0
beta = 5.0
tau = 1.0

[swarm]
radius = 5.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 1.0
dt = 1.0e-3
seed = 0
initial_box = 1.0
{law}
"""

EQUAL = "(rx - i*sin(0.2*t))**2"
WEIGHTED = "(1 + 0.5*i)*(rx - i*sin(0.2*t))**2"


def _check(blocks, cost=EQUAL):
    law = "" if blocks is None else "[law]\nblocks = [" + ", ".join(f'"{b}"' for b in blocks) + "]"
    p = parse_spec(SPEC.format(name="_".join(blocks or ["paper"]).replace("-", "_"),
                               cost=cost, law=law))
    der = derive(p)
    claims = check_proofs(der)
    return {c.id: c for c in claims}, {k.name: k for k in conclusions(claims)}, der


def _cx_holds(c, der):
    cx = c.counterexample
    return recheck(cx, None if cx.source == "generic" else der)[2]


@pytest.fixture(scope="module")
def printed():
    return _check(None)


@pytest.fixture(scope="module")
def pairwise():
    return _check(["pairwise"])


def test_printed_law_keeps_the_printed_claims(printed):
    by_id, concl, _ = printed
    assert by_id["T1.sum"].verdict == "refuted"
    assert by_id["T1.sum"].correction is not None        # the printed law's corrections stay
    assert "T1.Wdot.bound.inf" in by_id
    assert not any(i.startswith(("TW.", "T1.A.")) or i in ("L.smooth", "T1.W.ub")
                   for i in by_id)
    assert concl["centre tracks x*"].status.level == "not established"


def test_pairwise_sum_step_holds_and_the_chain_changes(printed, pairwise):
    by_id, concl, der = pairwise
    # the same ids for the same steps
    assert set(printed[0]) - {"T1.Wdot.bound.inf"} == set(by_id)
    assert by_id["T1.sum"].verdict == "proved"            # Σ_iΣ_j sgn(∂V_ij/∂x_i) = 0
    assert by_id["T1.W1dot.loop"].verdict == "proved"
    assert "[law pairwise]" in by_id["T1.sum"].claim
    assert concl["centre tracks x*"].status.level == "holds"
    assert "T1.H.solutions" in concl["centre tracks x*"].status.assumes
    # the W step: the printed inequality is refuted for a sum of sgns
    for cid in ("T1.Wdot.bound", "T1.Wdot.neg"):
        c = by_id[cid]
        assert c.verdict == "refuted", (cid, c.evidence)
        assert c.counterexample is not None and c.counterexample.N >= 3
        assert _cx_holds(c, der)                         # exact re-evaluation
    conn = concl["connectivity maintained"].status
    assert conn.level == "not established" and "T1.Wdot.neg" in conn.weakest


def test_weighted_sum_identity_and_weighted_centre():
    by_id, concl, _ = _check(["pairwise", "weighted"], WEIGHTED)
    assert by_id["TW.H.hessian"].verdict == "proved"
    assert by_id["TW.sum"].verdict == "proved"            # Σ A_i ẋ_i = Σ A_i φ_i
    assert by_id["TW.W1dot"].verdict == "proved"
    assert by_id["TW.xvbound"].verdict == "proved"
    assert "T1.xvbound" not in by_id and "T1.sum" not in by_id
    assert concl["weighted centre tracks x*"].status.level == "holds"
    assert "centre tracks x*" not in concl


def test_weighted_with_the_sign_of_the_sum_is_refused_with_a_hint():
    """``weighted`` with the printed single law (one sgn of the sum per agent) would run
    and miss x* (the checker refutes TW.sum for it): the spec is refused, naming the
    key and the law to use instead (issue 26 item 5)."""
    from symbolic.spec import SpecError
    with pytest.raises(SpecError) as err:
        _check(["weighted"], WEIGHTED)
    assert err.value.key == "law.blocks"
    assert "'pairwise+weighted'" in str(err.value) and "TW.sum" in str(err.value)


def test_boundary_layer_names_the_open_step():
    by_id, concl, _ = _check(["boundary-tanh"])
    assert by_id["L.smooth"].verdict == "proved"
    assert by_id["T1.Wdot.bound.eps"].verdict == "proved"
    ub = by_id["T1.W.ub"]
    assert ub.verdict == "not established" and "open" in ub.evidence
    conn = concl["collision avoidance"].status
    assert conn.level == "not established"
    assert {"T1.W.ub", "T1.Wdot.neg"} & set(conn.weakest)


def test_adaptive_per_edge_gains_keep_the_sum_and_refute_the_augmented_bound():
    """pairwise + adaptive: β_ij = β_ji per edge keeps Σ_iΣ_j β_ij sgn(∂V_ij/∂x_i) = 0
    (T1.sum proved, centre tracks x*); W + Σ_{i<j}(β_ij − β*)²/(2γ) does not decrease
    (the cross terms, as at fixed β): T1.A.neg refuted with a re-checkable counterexample."""
    by_id, concl, der = _check(["pairwise", "adaptive"])
    assert by_id["T1.sum"].verdict == "proved"
    assert by_id["T1.W1dot.loop"].verdict == "proved"
    assert concl["centre tracks x*"].status.level == "holds"
    assert by_id["T1.A.bounded"].verdict == "proved"
    for cid in ("T1.A.Vdot", "T1.A.neg"):
        c = by_id[cid]
        assert c.verdict == "refuted", (cid, c.evidence)
        names = {k for k, _ in c.counterexample.values}
        assert {"b1_2", "b1_3", "b2_3", "beta_star"} <= names      # one gain per edge
        assert _cx_holds(c, der)
    assert not any(i in by_id for i in ("T1.Wdot.bound", "T1.Wdot.neg", "T1.A.open"))
    conn = concl["connectivity maintained"].status
    assert conn.level == "not established" and "T1.A.neg" in conn.weakest


def test_adaptive_on_the_printed_single_law_is_refused():
    with pytest.raises(ValueError, match="per-edge sign terms"):
        _check(["adaptive"])


def test_extension_adaptive_names_the_open_step():
    by_id, concl, _ = _check(["extension", "adaptive"])
    law = by_id["T2.law"]
    assert law.verdict == "not established" and "β_ij = β_ji" in law.evidence
    assert "T2.law" in concl["connectivity maintained"].status.weakest


def test_extension_gain_condition_gets_its_verdict_from_the_run():
    """T2.H.gain for law extension: β ≥ ‖(Π⊗I)Φ‖₂/√λ₂ with the double-integrator φ_i at
    the internal velocity, sampled along one C run (gain_ratio_max), not "not established"."""
    from verify.theory.check_report import run_check
    law = '[law]\nblocks = ["extension"]'
    p = parse_spec(SPEC.format(name="ext_gain", cost=EQUAL, law=law))
    rep = run_check(p, certify=False)
    c = {c.id: c for c in rep.claims}["T2.H.gain"]
    assert c.verdict == "numerical", c.evidence
    assert "recorded samples" in c.evidence and "law extension" in c.claim
    assert rep.gains.dynamics == "double" and 0 < rep.gains.sampled < p.gains.beta
