"""codegen.emit.generate takes a Problem as well as a Derivation: the casadi backend then
runs without the SymPy derivation it does not read (issue 15, goal 3), with the same bytes."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from codegen.emit import backend_config, render
from symbolic.derive import derive
from symbolic.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]
#: the module (``symbolic.derive`` as an attribute is the function, re-exported by symbolic)
DERIVE = importlib.import_module("symbolic.derive")


@pytest.mark.parametrize("example", ["paper_single", "paper_double", "weighted_params"])
def test_casadi_from_a_problem_skips_derive_and_gives_the_same_bytes(example, monkeypatch):
    problem = load_spec(ROOT / f"examples/{example}.toml")
    config = backend_config("casadi")
    want = render(derive(problem), config)

    def refuse(*_a, **_k):
        raise AssertionError("the casadi backend called the SymPy derivation")

    monkeypatch.setattr(DERIVE, "derive", refuse)
    assert render(problem, config) == want


def test_sympy_from_a_problem_derives(monkeypatch):
    problem = load_spec(ROOT / "examples/paper_single.toml")
    config = backend_config("sympy")
    assert render(problem, config) == render(derive(problem), config)
    calls = []
    real = DERIVE.derive
    monkeypatch.setattr(DERIVE, "derive", lambda p: calls.append(p) or real(p))
    render(problem, config)
    assert calls == [problem]


def test_casadi_weighted_law_still_derives(monkeypatch):
    """law weighted: the derivation's constant-Hessian check (Derivation.weights) runs."""
    problem = load_spec(ROOT / "examples/weighted_single.toml")
    if not problem.law.weighted:
        pytest.fail("examples/weighted_single.toml no longer uses law weighted")
    calls = []
    real = DERIVE.derive
    monkeypatch.setattr(DERIVE, "derive", lambda p: calls.append(p) or real(p))
    render(problem, backend_config("casadi"))
    assert calls == [problem]
