"""Issue 14, item 10: was the formation reached?  `formation_verdict` on synthetic series,
and two short 3-agent 3-D double-integrator runs from the same start (d = 1, R = 2, a weak
cost): β = 20, where the sgn term locks the relative velocities and the spacing freezes
near 0.4 (the issue's 3-D example at β = 20, made small), and β = 0.05, where it reaches d."""

from __future__ import annotations

import json

import numpy as np
import pytest

from common import spec_text
from symbolic.spec import parse_spec
from verify.report.markdown import summary_table
from verify.report.plots import plot_result
from verify.sim.metrics import FORMATION_TOL, formation_verdict
from verify.sim.pipeline import run_spec

def spec(name: str, beta: float) -> str:
    return spec_text(name=name, dynamics="double", agents=3, state=["px", "py", "pz"],
                     cost="0.01*((px - sin(0.5*t))**2 + py**2 + pz**2)", alpha=1.0, beta=beta,
                     radius=2.0, spacing=1.0, potential="barrier", t_end=6.0, dt=1.0e-3, seed=1,
                     positions=[[0.0, 0.0, 0.0], [0.4, 0.0, 0.0], [0.2, 0.3, 0.1]])


def test_formation_verdict_definitions():
    t = np.linspace(0.0, 10.0, 101)
    reach = formation_verdict(t, 0.5 * np.exp(-t), 1.0)
    assert reach["formation_reached"] and reach["formation_tol"] == FORMATION_TOL
    assert reach["formation_reached_at"] == pytest.approx(2.35, abs=0.06)  # 0.5 e^-t = 0.05 at 2.30
    frozen = formation_verdict(t, 0.3 + 0.2 * np.exp(-3 * t), 1.0)
    assert not frozen["formation_reached"] and frozen["formation_verdict"].startswith("froze")
    assert 0.5 < frozen["formation_frozen_at"] < 1.5
    slow = formation_verdict(t, 0.5 - 0.04 * t, 1.0)                      # still closing in
    assert slow["formation_frozen_at"] is None and "still decreasing" in slow["formation_verdict"]
    fail = formation_verdict(t, np.r_[0.5 * np.exp(-t[:-1]), np.nan], 1.0)  # failure record
    assert fail["formation_reached"]


def _run(tmp_path, name, beta):
    r = run_spec(parse_spec(spec(name, beta)), tmp_path / name,
                 log=lambda m: None)
    return plot_result(r)


def test_formation_freezes_at_large_beta_and_is_reached_at_small_beta(tmp_path):
    big, small = _run(tmp_path, "freeze", 20.0), _run(tmp_path, "reach", 0.05)
    mb = json.loads((tmp_path / "freeze" / "metrics.json").read_text())
    ms = json.loads((tmp_path / "reach" / "metrics.json").read_text())
    assert mb["formation_reached"] is False and mb["formation_verdict"].startswith("froze away")
    assert mb["formation_frozen_at"] < 3.0 and mb["formation_error_mean"][-1] > 0.4
    assert ms["formation_reached"] is True and ms["formation_error_mean"][-1] < 0.05
    table = summary_table([big, small], warnings=False)
    assert "froze t≈" in table and "reached t≈" in table
    assert big.figures["formation"].exists()
