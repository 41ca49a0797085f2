"""Results that answer the user's question: each law measured by its own target, the
recommendation of `compare`, the law line and hints of `simulate`, report tables of one
line per row, sweep heat maps that do not stretch round-off and tick at grid values.  The measured example behind the frozen-formation hint is measured again
here (paper_double over 10 s, two values of β: about 3 s)."""

from __future__ import annotations

import math
import tempfile
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from symbolic.law import law_from_names, target
from symbolic.spec import load_spec
from verify.report.compare import recommend, target_label
from verify.report.hints import FROZEN_EXAMPLE, formation_hint, law_line, remedy_hint
from verify.sweep.plots import flat_value, grid_ticks

ROOT = Path(__file__).resolve().parents[1]


# -- the recommendation of `tvswarm compare` -------------------------------------------

def entry(value, conclusion="holds", status="ok", edges_lost=0, name="centre",
          proof=True):
    return {"status": status, "metrics": {"edges_lost": edges_lost, "min_distance": 0.3},
            "target": {"name": name, "metric": "center_error_tail_max", "value": value,
                       "conclusion": conclusion},
            "proof": {"conclusions": {}} if proof else {"status": "not checked (--no-proof)"}}


def test_recommend_picks_the_covered_law_with_the_smallest_target_error():
    doc = {"laws": {"paper": entry(0.48, "not established"),
                    "pairwise": entry(6.9e-6), "extension": entry(1.9e-6)}}
    rec = recommend(doc)
    assert rec["law"] == "extension"
    assert rec["line"] == ("recommended: extension (its conclusion: holds; centre error "
                           "1.9e-06; no collisions)")


def test_recommend_prefers_holds_to_holds_if_corrected_and_skips_unsafe_runs():
    doc = {"laws": {"a": entry(1e-9, "holds if corrected"), "b": entry(1e-3),
                    "c": entry(1e-12, status="collision"), "d": entry(1e-12, edges_lost=1)}}
    assert recommend(doc)["law"] == "b"
    doc["laws"].pop("b")
    assert recommend(doc)["law"] == "a"          # corrected typos still cover the spec


def test_recommend_says_when_no_law_covers_the_spec_and_names_the_best_measured():
    doc = {"laws": {"paper": entry(1.0, "not applicable"),
                    "pairwise": entry(0.5, "not established"),
                    "pw+w": entry(0.09, "not established", name="weighted centre")}}
    rec = recommend(doc)
    assert rec["law"] is None
    assert rec["line"].startswith("recommended: none — no law in the catalogue covers the spec")
    assert "best measured: pw+w (weighted centre error 0.09" in rec["line"]
    doc = {"laws": {n: {**e, "proof": {"status": "not checked (--no-proof)"}}
                    for n, e in doc["laws"].items()}}
    assert "no proof was checked" in recommend(doc)["line"]
    doc = {"laws": {"paper": entry(1.0, status="collision")}}
    assert "every run collided" in recommend(doc)["line"]


def test_each_law_has_its_own_target_and_the_figure_label_follows_them():
    pw = law_from_names("pairwise", "single")
    pww = law_from_names("pairwise+weighted", "single")
    assert target(pw, "single").metric == "center_error_tail_max"
    assert target(pww, "single").metric == "weighted_center_error_tail_max"
    assert target(pww, "single").conclusion == "weighted centre tracks x*"
    label = target_label([target(pw, "single"), target(law_from_names("", "single"), "single")])
    assert "weighted" not in label and label.startswith("centre error")
    assert target_label([target(pw, "single"), target(pww, "single")]).startswith(
        "centre / weighted centre error")


# -- simulate: the law line, the remedy, the frozen formation ---------------------------

def stand_in(problem, metrics: dict, applies: dict):
    """A RunResult as the hints read it: the problem, metrics.values, assumptions.applies."""
    return SimpleNamespace(problem=problem, metrics=SimpleNamespace(values=metrics),
                           assumptions=SimpleNamespace(applies=applies))


def test_law_line_names_the_law_its_target_and_its_conclusion():
    p = load_spec(ROOT / "examples/weighted_single.toml")
    r = stand_in(p, {"weighted_center_error_tail_max": 7.9e-6, "center_error_tail_max": 0.098},
                 {})
    line = law_line(r, {"conclusions": {"weighted centre tracks x*": "holds"}})
    assert line.startswith("law pairwise+weighted: its target is the weighted centre")
    assert "weighted centre error (tail max) 7.9e-06" in line
    assert "'weighted centre tracks x*': holds" in line and "0.098 is not this law's target" in line
    assert "not checked" in law_line(r, None)


def test_remedy_hint_only_for_the_printed_law_with_constant_hessians():
    p = load_spec(ROOT / "examples/weighted_single.toml")
    default = replace(p, law=law_from_names("", "single"))
    fails = {"theoremswarm": (False, ["agent 2 has sigma = 4"])}
    m = {"weighted_center_error_tail_max": 0.99, "center_error_tail_max": 1.0,
         "weighted_center_error": np.zeros(3)}
    hint = remedy_hint(stand_in(default, m, fails))
    assert hint is not None and 'blocks = ["pairwise", "weighted"]' in hint
    assert remedy_hint(stand_in(p, m, fails)) is None                     # already a law
    assert remedy_hint(stand_in(default, m, {"theoremswarm": (True, [])})) is None
    no_a = {k: v for k, v in m.items() if k != "weighted_center_error"}  # Hessians not constant
    assert remedy_hint(stand_in(default, no_a, fails)) is None


def _run(problem):
    from verify.sim.pipeline import run_spec
    with tempfile.TemporaryDirectory() as d:
        return run_spec(problem, Path(d), log=lambda *a: None, write_files=False, checks=False)


def test_frozen_formation_hint_rests_on_its_measured_example():
    """paper_double over 10 s: β = 20 freezes the spacing at once, β = 1 lets it settle
    further (the numbers FROZEN_EXAMPLE quotes, to the digits it quotes)."""
    from verify.sim.pipeline import with_overrides
    p = with_overrides(load_spec(ROOT / "examples/paper_double.toml"), t_end=10.0, dt=1e-3)
    got = {}
    for beta in (20.0, 1.0):
        r = _run(replace(p, gains=replace(p.gains, beta=beta)))
        got[beta] = (r.metrics.values["formation_error_mean"][-1], formation_hint(r))
    assert got[1.0][0] < got[20.0][0]
    assert f"{got[20.0][0]:.3g}" in FROZEN_EXAMPLE and f"{got[1.0][0]:.2f}" in FROZEN_EXAMPLE
    hint = got[20.0][1]
    assert hint is not None and hint.startswith("hint: the formation froze at t ≈ 0")
    assert "a smaller β" in hint and "at most m + 1 = 3 agents" in hint


# -- report.md: one line per row ---------------------------------------------------------

def test_check_report_markdown_keeps_one_line_per_row_and_links_the_full_data():
    from common import spec_text
    from symbolic.spec import parse_spec
    from verify.theory.check_report import CLAIM_WIDTH, EVIDENCE_WIDTH, run_check
    p = parse_spec(spec_text(name="md_small", dynamics="single", agents=3, state=["rx"],
                             cost="(rx - i*sin(0.2*t))**2", alpha=2.0, beta=5.0, tau=1.0,
                             t_end=0.5, dt=1e-3, initial_box=1.0))
    rep = run_check(p, simulate=False, certify=False)
    md = rep.to_markdown()
    linked = rep.to_markdown(full=("md_small/check.txt", "md_small/check.json"))
    steps = md.split("### Proof steps", 1)[1].split("\n\n")[1].splitlines()[2:]
    rows = [ln for ln in steps if ln.startswith("| ")]
    assert len(rows) == len(rep.claims)
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        assert len(cells[-1]) <= EVIDENCE_WIDTH + 8 and len(cells[-2]) <= CLAIM_WIDTH + 8, row
    assert any("[1]" in row for row in rows) and "Notes (the `[n]`" in md
    # with the files: the notes are there, not in the Markdown, which links them
    assert "Notes (the `[n]`" not in linked and "(md_small/check.txt)" in linked
    assert "(md_small/check.json)" in linked and len(linked) < len(md)
    refuted = [c for c in rep.claims if c.counterexample is not None and c.verdict == "refuted"]
    assert refuted and all(c.counterexample.to_text()[:200] not in "".join(rows) for c in refuted
                           if len(c.counterexample.to_text()) > EVIDENCE_WIDTH)


# -- sweep heat maps ---------------------------------------------------------------------

def test_heat_map_scale_is_flat_over_round_off_and_ticks_sit_on_grid_values():
    base = 0.4812345
    Z = np.array([[base, base * (1 + 1e-15)], [base * (1 - 2e-15), math.nan]])
    assert flat_value(Z) == pytest.approx(base, rel=1e-14)
    assert flat_value(np.array([[1.0, 1.0 + 1e-6]])) is None           # a real difference
    assert flat_value(np.zeros((2, 2))) == 0.0
    vals = np.linspace(1, 40, 20)
    ticks = grid_ticks(vals)
    assert set(ticks) <= set(vals) and ticks[0] == vals[0] and ticks[-1] == vals[-1]
    assert len(ticks) <= 12
    assert list(grid_ticks([0.0, 5.0, 10.0])) == [0.0, 5.0, 10.0]
