"""`tvswarm compare` (issue 12): exit codes, the files written, compare.json's schema, bad
input (exit 2 naming the key) and --force.  Lean: N = 3, m = 1, t_end = 0.5."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from common import spec_text
from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOUBLE = str(ROOT / "examples/paper_double.toml")

SMALL = dict(name="cmp_small", dynamics="single", agents=3, state=["rx"],
             cost="(rx - i*sin(0.2*t))**2", alpha=2.0, beta=5.0, tau=1.0, radius=5.0,
             spacing=0.5, potential="barrier", t_end=0.5, dt=1.0e-3, seed=0, initial_box=1.0)
SPEC = spec_text(**SMALL)

PROOF_KEYS = {"proved", "checked", "refuted", "numerical", "assumed", "not_applicable", "open",
              "budget", "refuted_steps", "conclusions", "needs"}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    p = tmp_path_factory.mktemp("cmp") / "small.toml"
    p.write_text(SPEC)
    return p


def test_compare_writes_json_md_and_figures_then_force(capsys, spec, tmp_path):
    out = tmp_path / "cmp"
    code, stdout, err = run(capsys, "compare", spec, "--laws", "paper,pairwise", "--out", out)
    assert code == 0, err
    for f in ("compare.json", "compare.md", "compare_center.png", "compare_distance.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    doc = json.loads((out / "compare.json").read_text())
    assert set(doc) == {"spec", "laws", "recommendation"} and doc["spec"] == "cmp_small"
    assert list(doc["laws"]) == ["paper", "pairwise"]
    for name, e in doc["laws"].items():
        assert set(e) == {"status", "metrics", "target", "proof", "uses"}, name
        assert e["target"]["name"] == "centre"            # neither law is weighted
        assert e["target"]["value"] == e["metrics"]["center_error_tail_max"]
        assert e["status"] == "ok"
        assert {"center_error_tail_max", "min_distance", "edges_lost", "formation_error_tail_max",
                "sign_switches_per_second", "beta_max"} <= set(e["metrics"])
        assert set(e["proof"]) == PROOF_KEYS, name
        assert all(isinstance(e["proof"][k], int) for k in ("proved", "refuted", "numerical"))
    assert "T1.sum" in doc["laws"]["paper"]["proof"]["refuted_steps"]      # printed law
    pw = doc["laws"]["pairwise"]["proof"]
    assert "T1.sum" not in pw["refuted_steps"] and "T1.Wdot.bound" in pw["refuted_steps"]
    assert pw["conclusions"]["centre tracks x*"] == "holds"
    assert doc["laws"]["pairwise"]["target"]["conclusion"] == "holds"
    # pairwise is the one law whose own proof covers the spec: it is recommended, last
    assert doc["recommendation"]["law"] == "pairwise"
    assert stdout.splitlines()[-2] == doc["recommendation"]["line"]
    assert stdout.splitlines()[1].split()[:4] == ["pairwise", "ok", "centre", "error"]
    md = (out / "compare.md").read_text()
    assert "compare_center.png" in md and "pairwise" in md
    assert "## What each law uses" in md and "relative positions" in doc["laws"]["pairwise"]["uses"]
    assert "compare.md" in stdout

    # an existing output directory needs --force, and is left as it was without it
    before = (out / "compare.json").read_text()
    code, _, err = run(capsys, "compare", spec, "--laws", "pairwise", "--out", out)
    assert code == 2 and "--force" in err and "Traceback" not in err
    assert (out / "compare.json").read_text() == before
    code, _, err = run(capsys, "compare", spec, "--laws", "pairwise", "--out", out, "--force",
                       "--no-proof")
    assert code == 0, err
    doc = json.loads((out / "compare.json").read_text())
    assert list(doc["laws"]) == ["pairwise"]                 # replaced, not merged
    assert doc["laws"]["pairwise"]["proof"]["status"] == "not checked (--no-proof)"
    # the old law's run is gone; only its build cache is kept (codegen.atomic)
    left = {f.relative_to(out / "paper").parts[0] for f in (out / "paper").rglob("*")
            if f.is_file()}
    assert left <= {"build"}, left


@pytest.mark.parametrize("laws, spec_path, fragment", [
    ("paper,nope", None, "nope"),                   # unknown law block
    ("pairwise", DOUBLE, "pairwise"),               # a law that does not fit the dynamics
    ("extension", DOUBLE, "extension"),
    ("", None, "--laws"),
])
def test_compare_bad_input_exit_2_names_the_key(capsys, spec, tmp_path, laws, spec_path,
                                                fragment):
    out = tmp_path / "bad"
    code, _, err = run(capsys, "compare", spec_path or spec, "--laws", laws, "--out", out)
    assert code == 2
    assert "--laws" in err and fragment in err and "Traceback" not in err
    assert err.count("\n") == 1
    assert not out.exists() or not any(out.iterdir())


def test_compare_epsilon_runs_each_boundary_law_at_each_width(capsys, spec, tmp_path):
    """--epsilon: every law with a boundary block runs once per ε (LAW@eps=E), the others
    once; compare.md has the table against ε (the checker's Ẇ residual for the printed
    placement, "no bound derived" for pairwise) and the log-log figure."""
    out = tmp_path / "eps"
    code, _, err = run(capsys, "compare", spec, "--laws",
                       "pairwise,boundary-sat,pairwise+boundary-tanh", "--epsilon", "0.05,0.5",
                       "--out", out, "--no-proof", "--t-end", "0.2")
    assert code == 0, err
    doc = json.loads((out / "compare.json").read_text())
    assert list(doc["laws"]) == ["pairwise", "boundary-sat@eps=0.05", "boundary-sat@eps=0.5",
                                 "pairwise+boundary-tanh@eps=0.05",
                                 "pairwise+boundary-tanh@eps=0.5"]
    assert all(e["status"] == "ok" for e in doc["laws"].values())
    assert (out / "compare_epsilon.png").stat().st_size > 0
    md = (out / "compare.md").read_text()
    assert "Tracking error against ε" in md and "compare_epsilon.png" in md
    rows = [ln for ln in md.splitlines() if ln.startswith("| boundary-sat | ")
            or ln.startswith("| pairwise+boundary-tanh | ")]
    assert len(rows) == 4
    # κ = 1/4 (sat): βNmκε = 5 * 3 * 1 * 0.25 * 0.05
    assert "βNmκε = 0.188" in rows[0] and "not a tracking bound" in rows[0]
    assert all("no bound derived" in r for r in rows[2:])


@pytest.mark.parametrize("value", ["0,0.1", "-1", "abc", "inf", "0.1,0.1", ","])
def test_compare_bad_epsilon_exit_2_names_the_option(capsys, spec, tmp_path, value):
    code, _, err = run(capsys, "compare", spec, "--laws", "boundary-sat", "--epsilon", value,
                       "--out", tmp_path / "bad")
    assert code == 2 and "--epsilon" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()


def test_law_proofs_are_cached_by_law_and_spec_and_a_budget_cut_is_not(capsys, spec, tmp_path):
    """A second compare of the same spec reuses each law's proof (same summary); a budget
    that cuts the proofs short still gives every run and lists the cut steps, and such a
    partial proof is never cached."""
    from verify.report import law_proofs
    law_proofs._MEMO.clear()
    # a spec of its own: a complete proof of the module's spec may be cached already
    # (and would rightly be reused even under a tiny budget)
    spec = tmp_path / "own.toml"
    spec.write_text(spec_text(**(SMALL | dict(name="cmp_cache", cost="(rx - i*sin(0.3*t))**2"))))
    code, _, err = run(capsys, "compare", spec, "--laws", "paper,pairwise", "--out",
                       tmp_path / "a", "--budget", "0.001")
    assert code == 0, err
    cut = json.loads((tmp_path / "a" / "compare.json").read_text())
    for name, e in cut["laws"].items():
        assert e["status"] == "ok", name                       # the runs always finish
        assert e["proof"]["budget"] and set(e["proof"]["budget"]) <= set(e["proof"]["open"])
    assert law_proofs._MEMO == {}
    code, _, err = run(capsys, "compare", spec, "--laws", "paper,pairwise", "--out", tmp_path / "b")
    assert code == 0 and "cached" not in err
    first = json.loads((tmp_path / "b" / "compare.json").read_text())
    code, _, err = run(capsys, "compare", spec, "--laws", "paper,pairwise", "--out", tmp_path / "c")
    assert code == 0 and err.count("cached") == 2, err
    again = json.loads((tmp_path / "c" / "compare.json").read_text())
    for name in ("paper", "pairwise"):
        assert again["laws"][name]["proof"] == first["laws"][name]["proof"]
        assert first["laws"][name]["proof"]["budget"] == []
        # what the wall cut is missing from the partial proof, not claimed there
        assert cut["laws"][name]["proof"]["proved"] < first["laws"][name]["proof"]["proved"]
    code, _, err = run(capsys, "compare", spec, "--laws", "paper", "--out", tmp_path / "d",
                       "--budget", "-3")
    assert code == 2 and "--budget" in err
