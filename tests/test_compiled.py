"""The Python side of the controller terms' interface: argument validation shared by
:class:`symbolic.numeric.NumericTerms` and :class:`codegen.compiled.CompiledController`,
and the content-addressed build of the latter (the values are checked against exact
SymPy in tests/test_differential.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codegen.compiled import CompiledController
from symbolic.derive import derive
from symbolic.numeric import METHODS, NumericTerms
from symbolic.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def impls(tmp_path_factory):
    der = derive(load_spec(ROOT / "examples/paper_double.toml"))
    build = tmp_path_factory.mktemp("compiled")
    return der, build, {"numeric": NumericTerms(der),
                        "sympy": CompiledController(der, "sympy", build_dir=build)}


def test_same_library_for_the_same_sources(impls):
    der, build, got = impls
    again = CompiledController(der, "sympy", build_dir=build)
    assert again.library_path == got["sympy"].library_path
    assert again.lib is got["sympy"].lib                 # loaded once per process
    assert len(list(build.glob("lib*.so"))) == 1
    assert not list(build.glob(".*.tmp"))


@pytest.mark.parametrize("name", ["numeric", "sympy"])
def test_arguments_are_validated(impls, name):
    _, _, got = impls
    c = got[name]
    x, v = [0.1, 0.2], [0.0, 0.3]
    for bad in (0, 7, -1):
        with pytest.raises(ValueError, match=r"i: the agent index must be in 1\.\.6"):
            c.phi(bad, 0.0, x, v)
    with pytest.raises(ValueError, match="i: the agent index must be an integer"):
        c.grad(1.0, 0.0, x)
    with pytest.raises(ValueError, match=r"x: expected shape \(\.\.\., 2\)"):
        c.grad(1, 0.0, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="v: required for the double integrator"):
        c.phi(1, 0.0, x, None)
    with pytest.raises(ValueError, match=r"rel_x: expected shape \(2, 2\)"):
        c.control(1, 0.0, x, v, [[1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [True, False])
    with pytest.raises(ValueError, match="initial"):
        c.potential([1.0, 0.0], 2)
    assert np.all(np.isnan(c.unchecked.phi(7, 0.0, x, v)))
    assert all(callable(getattr(c, m)) for m in METHODS)


def test_batches_match_points(impls):
    _, _, got = impls
    rng = np.random.default_rng(0)
    t = rng.uniform(0, 5, 4)
    x, v = rng.uniform(-2, 2, (4, 2)), rng.uniform(-1, 1, (4, 2))
    for c in got.values():
        batch = c.phi(3, t, x, v)
        assert batch.shape == (4, 2)
        for k in range(4):
            np.testing.assert_array_equal(batch[k], c.phi(3, t[k], x[k], v[k]))
        assert c.hessian(2, t, x).shape == (4, 2, 2)
        assert np.shape(c.potential(x, True)) == (4,)
