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
    for name, c in got.items():
        batch = c.phi(3, t, x, v)
        assert batch.shape == (4, 2)
        for k in range(4):
            if name == "numeric":
                # NumPy's array loops (SIMD) and its scalar path may round sin/cos
                # differently by an ulp (NumPy 1.26); the compiled C is bit-exact
                np.testing.assert_array_max_ulp(batch[k], c.phi(3, t[k], x[k], v[k]), maxulp=1)
            else:
                np.testing.assert_array_equal(batch[k], c.phi(3, t[k], x[k], v[k]))
        assert c.hessian(2, t, x).shape == (4, 2, 2)
        assert np.shape(c.potential(x, True)) == (4,)


# ---------------------------------------------------------------------------
# neighbours' indices (nb) and initial pairs of the batched form
# ---------------------------------------------------------------------------

def _hexagon(tmp_path_factory):
    der = derive(load_spec(ROOT / "examples" / "hexagon_single.toml"))
    return der, CompiledController(der, "sympy", build_dir=tmp_path_factory.mktemp("hex"))


@pytest.fixture(scope="module")
def hexagon(tmp_path_factory):
    return _hexagon(tmp_path_factory)


def test_control_with_nb_reads_each_pairs_spacing(hexagon):
    """examples/hexagon_single.toml has a per-pair spacing table: u_i with nb equals
    the sum over the neighbours of the potential gradient at each pair's own d_ij
    (NAME_potential_grad with that d), plus phi_i."""
    import ctypes as C
    der, c = hexagon
    table = np.asarray(der.problem.swarm.spacing_matrix(der.problem.N))
    assert len(set(table[np.triu_indices(der.problem.N, 1)])) > 1     # really per pair
    x = np.array([0.3, -0.2])
    rel = np.array([[0.9, 0.1], [-0.4, 1.1]])
    N = der.problem.N
    i, j1, j2 = next((i, j1, j2) for i in range(1, N + 1) for j1 in range(1, N + 1)
                     for j2 in range(1, N + 1) if len({i, j1, j2}) == 3
                     and table[i - 1, j1 - 1] != table[i - 1, j2 - 1])
    nb, initial = [j1, j2], [True, True]
    u = c.control(i, 0.5, x, None, rel, None, initial, nb=nb)
    g = c.problem.gains
    s = np.zeros(2)
    R = c.params.R
    for k, j in enumerate(nb):
        out = np.empty(2)
        r = np.ascontiguousarray(rel[k])
        c._c["potential_grad"](r.ctypes.data_as(c._pr), 1, R, float(table[i - 1, j - 1]),
                               out.ctypes.data_as(c._pr))
        s += out
    sig = np.sign(s)
    want = -g.alpha * s - g.beta * sig + c.phi(i, 0.5, x)
    assert np.allclose(u, want, rtol=1e-13, atol=1e-13)
    # the two neighbours' spacings differ, so swapping their indices changes u
    assert not np.allclose(c.control(i, 0.5, x, None, rel, None, initial, nb=[j2, j1]), u)
    assert np.array_equal(c.control_gains(i, 0.5, x, None, rel, None, initial,
                                          g.alpha, g.beta, nb=nb), u)


def test_nb_is_validated_by_name(hexagon):
    der, c = hexagon
    x, rel = np.zeros(2), np.array([[0.9, 0.1]])
    with pytest.raises(ValueError, match=r"nb: a per-pair spacing table needs"):
        c.control(1, 0.0, x, None, rel, None, [True])
    for bad, msg in (([1], r"nb\[0\]: expected an agent index in 1\.\.7 other than i = 1"),
                     ([9], r"nb\[0\]"), ([2.5], r"nb\[0\]: expected an integer"),
                     ([2, 3], r"nb: expected 1 agent indices")):
        with pytest.raises(ValueError, match=msg):
            c.control(1, 0.0, x, None, rel, None, [True], nb=bad)
    with pytest.raises(ValueError, match=r"nb: NumericTerms evaluates V_ij at one spacing"):
        NumericTerms(der).control(1, 0.0, x, None, rel, None, [True], nb=[2])


def test_control_batch_takes_the_initial_pairs(hexagon):
    der, c = hexagon
    N = der.problem.N
    rng = np.random.default_rng(3)
    X = rng.uniform(-1.5, 1.5, (N, 2))
    ini = rng.random((N, N)) < 0.5
    ini = np.triu(ini, 1)
    ini = ini | ini.T
    U = c.control_batch(0.2, X, initial=ini)
    R = c.params.R
    for i in range(1, N + 1):
        nb = [j for j in range(N) if j != i - 1 and np.linalg.norm(X[i - 1] - X[j]) < R]
        rel = np.array([X[i - 1] - X[j] for j in nb]) if nb else None
        u = c.control(i, 0.2, X[i - 1], None, rel, None, [bool(ini[i - 1, j]) for j in nb],
                      nb=[j + 1 for j in nb] if nb else None)
        assert np.array_equal(U[i - 1], u)
    assert not np.array_equal(U, c.control_batch(0.2, X))     # all-initial differs
    with pytest.raises(ValueError, match="initial: expected"):
        c.control_batch(0.2, X, initial=np.ones((N, N)))
    asym = np.zeros((N, N), dtype=bool)
    asym[0, 1] = True
    with pytest.raises(ValueError, match="initial: must be symmetric"):
        c.control_batch(0.2, X, initial=asym)
