"""Assumption checks (issue 14 item 4): the uniform as1 certificate, the verdict caches
(in-process and on disk) and ``--no-checks``.  No timings here: bench/checks.py."""

import json

import pytest
import sympy as sp

import symbolic.assumptions as A
from common import spec_text
from symbolic import check_cache
from symbolic.convexity import uniform_modulus
from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.cli import main

LOGCOSH = "log(cosh(rx - i*sin(0.2*t))) + log(cosh(ry)) + 0.25*(rx**2 + ry**2)"


def spec(cost=LOGCOSH, agents=2, beta=5.0):
    return parse_spec(spec_text(name="lc", dynamics="single", agents=agents, state=["rx", "ry"],
                                cost=cost, alpha=2.0, beta=beta, tau=1.0, radius=5.0,
                                spacing=0.5, t_end=10.0, dt=1.0e-3))


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh disk cache and empty in-process caches; counts the real computations."""
    monkeypatch.setenv("TVSWARM_CACHE", str(tmp_path))
    check_cache.clear_memory()
    calls = []
    real = A._check_uncached

    def counting(der):
        calls.append(der.problem.costs[0].source)
        return real(der)
    monkeypatch.setattr(A, "_check_uncached", counting)
    yield tmp_path / "assumptions", calls
    check_cache.clear_memory()


def as1(rep):
    return [v for v in rep.verdicts if v.label == "as1"]


def test_logcosh_as1_uniform_modulus_half(cache):
    rep = A.check_assumptions(derive(spec()))
    vs = as1(rep)
    assert vs and all(v.holds is True and v.method == "certified" for v in vs)
    assert all("uniform modulus >= 0.5 for all x, t" in v.detail for v in vs)
    xs = next(v for v in rep.verdicts if v.label == "x*-exists")
    assert xs.holds is True
    from verify.theory.proofs.engine import as1_result
    assert as1_result(rep).verdict == "proved"


def test_not_uniformly_strongly_convex_is_not_certified(cache):
    # sech²(rx) -> 0 as rx -> ±inf: strongly convex on every box, with no uniform modulus
    rep = A.check_assumptions(derive(spec("log(cosh(rx)) + ry**2")))
    assert all(v.holds is not True for v in as1(rep))
    rx, ry, t = sp.symbols("rx ry t", real=True)
    for f in (sp.log(sp.cosh(rx)) + ry**2, rx**4 + ry**2, sp.sqrt(1 + rx**2) + ry**2,
              rx**2 + ry**2 + sp.sin(rx * ry) / 4):
        m, _ = uniform_modulus(sp.hessian(f, (rx, ry)), (rx, ry, t))
        assert m is None or m.lower <= 0, f
    m, _ = uniform_modulus(sp.hessian(sp.exp(rx) + rx**2 + ry**2, (rx, ry)), (rx, ry, t))
    assert m is not None and m.lower == 2.0          # e^rx >= 0 dropped, exactly 2 left


def test_certified_beta_is_finite_for_logcosh(cache):
    from verify.theory.gains import gain_report
    der = derive(spec())
    g = gain_report(der, A.check_assumptions(der))
    assert g.certified is not None and 0 < g.certified.upper < 1e3
    assert g.certified.attained <= g.certified.upper


def test_cache_hit_miss_and_name_insensitive(cache):
    folder, calls = cache
    r1 = A.check_assumptions(derive(spec()))
    assert len(calls) == 1 and len(list(folder.glob("*.json"))) == 1
    assert A.check_assumptions(derive(spec())) is r1          # in-process hit
    check_cache.clear_memory()
    r2 = A.check_assumptions(derive(spec(beta=9.0)))          # disk hit: beta not read
    assert len(calls) == 1 and r2.to_dict() == r1.to_dict()
    A.check_assumptions(derive(spec(LOGCOSH.replace("0.25", "0.3"))))   # changed cost
    assert len(calls) == 2 and len(list(folder.glob("*.json"))) == 2


def test_corrupted_or_foreign_cache_file_is_recomputed(cache):
    folder, calls = cache
    good = A.check_assumptions(derive(spec())).to_dict()
    [path] = folder.glob("*.json")
    other = spec("rx**2 + ry**2")
    A.check_assumptions(derive(other))
    other_path = next(p for p in folder.glob("*.json") if p != path)
    doc = json.loads(path.read_text())
    tampered = json.loads(json.dumps(doc))
    tampered["payload"]["verdicts"][0][2] = False              # checksum no longer matches
    wrong_shape = dict(doc, payload={"verdicts": 3}, sha256=check_cache._digest({"verdicts": 3}))
    for content in ("{not json", "", json.dumps(tampered), json.dumps(wrong_shape),
                    other_path.read_text()):                     # a different spec's entry
        path.write_text(content)
        check_cache.clear_memory()
        n = len(calls)
        assert A.check_assumptions(derive(spec())).to_dict() == good
        assert len(calls) == n + 1                               # recomputed, not trusted
    assert json.loads(path.read_text())["key"] == path.stem      # and rewritten whole
    assert not list(folder.glob("*.tmp"))


def test_cache_off(cache, monkeypatch):
    folder, calls = cache
    monkeypatch.setenv("TVSWARM_CACHE", "off")
    A.check_assumptions(derive(spec()))
    check_cache.clear_memory()
    A.check_assumptions(derive(spec()))
    assert len(calls) == 2 and not folder.exists()


def test_premise_spec_revives_sigma_and_g(cache):
    folder, calls = cache
    p = spec("(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2")
    r1 = A.check_assumptions(derive(p))
    check_cache.clear_memory()
    r2 = A.check_assumptions(derive(p))
    assert len(calls) == 1 and r2.sigma == r1.sigma == 2 and r2.g == r1.g


def test_no_checks_derive_and_check(cache, capsys, tmp_path):
    f = tmp_path / "lc.toml"
    f.write_text(spec().source or "")
    if not f.read_text():
        pytest.fail("parse_spec keeps no source")
    assert main(["derive", str(f), "--no-checks"]) == 0
    out = capsys.readouterr().out
    assert "NOT CHECKED (--no-checks)" in out and "[  holds]" not in out
    assert main(["derive", str(f), "--no-checks", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["assumptions"]["skipped"] is True and doc["assumptions"]["verdicts"] == []
    code = main(["check", str(f), "--no-checks", "--no-simulate", "--budget", "0.5",
                 "--no-progress", "--report-only"])
    out = capsys.readouterr().out
    assert code == 0 and "NOT CHECKED (--no-checks)" in out
    assert "assumption checks skipped (--no-checks)" in out
    assert "[  holds]" not in out
    _, calls = cache
    assert calls == []                                       # nothing was computed


def test_skipped_report_claims_nothing():
    from verify.theory.proofs.engine import as1_result, xstar_result
    rep = A.skipped_report(None)
    assert as1_result(rep).verdict == "not established"
    assert xstar_result(rep).verdict == "not established"
    assert rep.skipped and "NOT CHECKED" in rep.to_text() and rep.applies == {}
