"""Verdicts (README "Verdicts"): never a false "proved", a budget that is a wall, a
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


def test_double_integrator_with_nine_agents_is_checked_without_a_crash():
    """A 9-agent double integrator reaches the sgnnorm steps: a verdict for T2.sgn3, not
    a traceback."""
    p = parse_spec(DOUBLE9)
    rep = run_check(p, der=derive(p), simulate=False, certify=False, budget=120.0)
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
    code, doc = _check(capsys, ok)
    corrected = [c for c in doc["claims"] if c["verdict"] == "refuted"]
    assert code == 0 and doc["exit_code"] == 0, doc["failures"]
    assert doc["fail_on"] == ["gains", "conclusions", "steps"]
    if corrected:                                       # the paper's typos are there
        code, doc = _check(capsys, ok, "--fail-on", "corrected")
        assert code == 1 and any("holds if corrected" in f for f in doc["failures"])
    import re
    low = tmp_path / "low.toml"
    low.write_text(re.sub(r"(?m)^beta = .*$", "beta = 0.01", ok.read_text(), count=1))
    code, doc = _check(capsys, low)
    assert code == 1 and any(f.startswith("gains.beta") for f in doc["failures"])
    code, doc = _check(capsys, low, "--fail-on", "none")
    assert code == 0 and doc["failures"] == []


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


def test_no_run_says_why(tmp_path):
    """Without --no-simulate, the gain claim never blames the flag."""
    p = parse_spec(DOUBLE9)
    rep = run_check(p, der=derive(p), simulate=False, certify=False, budget=60.0)
    gain = {c.id: c for c in rep.claims}["T2.H.gain"]
    assert "--no-simulate" in gain.evidence
    rep = run_check(p, der=derive(p), simulate=True, certify=False, budget=0.001)
    gain = {c.id: c for c in rep.claims}["T2.H.gain"]
    assert "--no-simulate" not in gain.evidence


def test_disconnected_start_is_bad_input_for_check_as_for_compare(capsys, tmp_path):
    """README "Start-state errors" (exit 2): check agrees with simulate and compare."""
    from verify.cli import main
    far = DOUBLE9.replace("[4.2], [4.8]]", "[4.2], [40.0]]")
    spec = tmp_path / "far.toml"
    spec.write_text(far)
    for argv in (["check", str(spec), "--budget", "30"],
                 ["compare", str(spec), "--laws", "paper", "--out", str(tmp_path / "c")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "disconnected" in err and "Traceback" not in err, err
