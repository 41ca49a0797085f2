"""Fused constant-Hessian kernels with a run-time τ, and the matrix-form ``affine_form``
(issue 15 goal 4).

* ``affine_form`` (two passes: local forms, then FLINT integer row vectors) returns the
  *same* :class:`Affine` (``==``: exact Fractions, same atoms in the same order) as the
  previous implementation (dict-of-fmpq linear forms, kept below as the reference) on
  the shipped specs and the bench specs.
* With ``scalar=TAU`` the map of :func:`symbolic.derive.runtime_phi_single` is exactly
  the derivation's φ_i = −H_i⁻¹(τ∇f_i + ∂t∇f_i) of Eq. (usingleswarm) (the difference
  expands to 0: a polynomial identity in x, τ and the time atoms), and τ², 1/τ, sin(τ)
  or τ times a step that already carries τ are refused.
* Differential: the fused run-time-τ C (the default config) agrees with the generic C
  of the same derivation (``structure=False``: the LDLᵀ program with the symbol τ,
  printed with CSE) to 1e-12 relative on random points (x, t, τ), for every shipped
  spec and every bench spec with constant Hessians; and the same comparison rejects the
  fused C with one coefficient perturbed by 1e-9 relative.
"""

from __future__ import annotations

import hashlib
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from flint import fmpq

from bench import specs as bench_specs
from bench.harness import SCALING_SPEC
from codegen.compiled import CompiledController, GeneratedSources, build_library
from codegen.emit import generate
from codegen.sympy.config import SympyConfig
from codegen.sympy.structure import Affine, _NotAffine, _const, affine_form, constant_hessian
from symbolic.derive import TAU, derive, runtime_phi_single
from symbolic.spec import parse_spec

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.stem for p in (ROOT / "examples").glob("*.toml"))
BENCH = {
    "dense2": lambda: bench_specs.dense(2),
    "dense6": lambda: bench_specs.dense(6),
    "dense12": lambda: bench_specs.dense(12),
    "dense24": lambda: bench_specs.dense(24),
    "dense2_single": lambda: bench_specs.dense(2, dynamics="single"),
    "dense6_single": lambda: bench_specs.dense(6, dynamics="single"),
    "dense12_single": lambda: bench_specs.dense(12, dynamics="single"),
    "nq6_single": lambda: bench_specs.dense(6, dynamics="single", nonquadratic=True),
    "harness_scale": lambda: SCALING_SPEC.format(N=5, box=2.0),
}


def _text(case: str) -> str:
    return BENCH[case]() if case in BENCH else (ROOT / "examples" / f"{case}.toml").read_text()


# ---------------------------------------------------------------------------
# the previous affine_form (dict-of-fmpq linear forms): the reference
# ---------------------------------------------------------------------------

_ONE = sp.S.One


class _DictLinearizer:
    def __init__(self, inputs):
        self.inputs = set(inputs)
        self.forms: dict = {}
        self.live = set(inputs)
        self.memo: dict = {}

    def add_step(self, sym, expr):
        self.forms[sym] = self(expr)
        self.live.add(sym)

    def __call__(self, e):
        got = self.memo.get(e)
        if got is None:
            got = self.memo[e] = self._lin(e)
        return got

    def _lin(self, e):
        if not isinstance(e, sp.Expr):
            raise _NotAffine
        fs = e.free_symbols
        if not fs:
            return {_ONE: _const(e)} if e != 0 else {}
        if not fs & self.live:
            return self._time(e)
        if e.is_Symbol:
            return self.forms[e] if e in self.forms else {e: fmpq(1)}
        if e.is_Add:
            return _dsum(self(a) for a in e.args)
        if e.is_Mul:
            coef, live = fmpq(1), []
            for f in e.args:
                if not f.free_symbols:
                    coef *= _const(f)
                elif f.free_symbols & self.live:
                    live.append(f)
                else:
                    raise _NotAffine
            if len(live) != 1:
                raise _NotAffine
            return _dscale(self(live[0]), coef)
        raise _NotAffine

    def _time(self, e):
        if e.is_Add:
            return _dsum(self._time(a) for a in e.args)
        if e.is_Mul:
            coef, rest = fmpq(1), []
            for f in e.args:
                if f.free_symbols:
                    rest.append(f)
                else:
                    coef *= _const(f)
            if len(rest) == 1 and rest[0].is_Add:
                return _dscale(self._time(rest[0]), coef)
            return {sp.Mul(*rest): coef}
        return {e: fmpq(1)}


def _dsum(forms):
    out: dict = {}
    for f in forms:
        for k, c in f.items():
            s = out.get(k, 0) + c
            if s:
                out[k] = s
            else:
                out.pop(k, None)
    return out


def _dscale(form, c):
    if c == 1:
        return form
    return {} if not c else {k: v * c for k, v in form.items()}


def _reference_affine_form(steps, outputs, inputs) -> Affine | None:
    lin = _DictLinearizer(inputs)
    try:
        for sym, expr in steps:
            lin.add_step(sym, expr)
        forms = [lin(sp.sympify(e)) for e in outputs]
    except _NotAffine:
        return None
    inputs = tuple(inputs)
    atoms = sorted({k for f in forms for k in f if k is not _ONE and k not in lin.inputs},
                   key=sp.default_sort_key)

    def frac(q):
        return Fraction(0) if q is None else Fraction(int(q.p), int(q.q))

    cols = inputs + tuple(atoms)
    return Affine(inputs, tuple(atoms), tuple(tuple(frac(f.get(c)) for c in cols) for f in forms),
                  tuple(frac(f.get(_ONE)) for f in forms))


@pytest.mark.parametrize("case", SHIPPED + sorted(BENCH))
def test_affine_form_is_the_previous_one(case):
    der = derive(parse_spec(_text(case)))
    sy = der.symbols
    inputs = tuple(sy.x) + tuple(sy.v)
    checked = 0
    agents = der.agents[:2]          # (m = 24: the reference takes ~0.5 s per program)
    for a in agents:
        progs = [a.phi_single, a.phi_double, a.S, runtime_phi_single(a, "r")]
        for prog in progs:
            new = affine_form(prog.steps, list(prog.out), inputs)
            assert new == _reference_affine_form(prog.steps, list(prog.out), inputs), (case, a.i)
            checked += new is not None
    # every constant-Hessian program is fused (the run-time-τ one only with scalar=TAU)
    want = sum(3 for a in agents if constant_hessian(a.hessian))
    assert checked == want


def test_the_equality_check_can_fail():
    x, y, t = sp.symbols("x y t", real=True)
    s = sp.Symbol("s", real=True)
    a = affine_form(((s, 3 * x + sp.sin(t)),), [s / 2 - y], (x, y))
    b = _reference_affine_form(((s, 3 * x + sp.sin(t)),), [s / 2 - y + x / 10 ** 12], (x, y))
    assert a != b


# ---------------------------------------------------------------------------
# the τ-affine map is exactly the derivation's φ_i
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["paper_single", "weighted_single", "hexagon_single",
                                  "dense2_single", "dense6_single"])
def test_tau_map_is_exactly_the_derivation(case):
    der = derive(parse_spec(_text(case)))
    sy = der.symbols
    inputs = tuple(sy.x) + tuple(sy.v)
    for a in der.agents[:3]:
        prog = runtime_phi_single(a, "r")
        aff = affine_form(prog.steps, list(prog.out), inputs, TAU)
        assert aff is not None and aff.scalar == TAU
        assert all(TAU not in atom.free_symbols for atom in aff.atoms)
        for got, want in zip(aff.expressions(), prog.explicit()):
            assert sp.expand(got - want) == 0
        # φ = −τ x − H⁻¹(τ c + c'): the τ¹ part's x block is −I, the τ⁰ part has no x
        m = len(sy.x)
        assert [list(r[:m]) for r in aff.scaled] == [[-int(r == c) for c in range(m)]
                                                     for r in range(m)]
        assert all(not any(r[:len(inputs)]) for r in aff.coef)


def test_tau_map_refusals():
    x, y, t = sp.symbols("x y t", real=True)
    s, q = sp.symbols("s q", real=True)
    tau = TAU
    ok = affine_form(((s, tau * (3 * x + sp.sin(t)) + sp.cos(t)),), [s / 2 - y], (x, y), tau)
    assert ok is not None and ok.atoms == (sp.sin(t), sp.cos(t))
    assert sp.expand(ok.expressions()[0] - (tau * (3 * x + sp.sin(t)) + sp.cos(t)) / 2 + y) == 0
    assert affine_form((), [tau ** 2 * x], (x, y), tau) is None
    assert affine_form((), [x / tau], (x, y), tau) is None
    assert affine_form((), [sp.sin(tau) * x], (x, y), tau) is None
    assert affine_form((), [x + sp.exp(tau * t)], (x, y), tau) is None
    # τ times a step that already carries τ: degree 2
    assert affine_form(((s, tau * x), (q, tau * s)), [q], (x, y), tau) is None
    # without the scalar, τ times the state is a run-time factor: refused as before
    assert affine_form(((s, tau * x),), [s], (x, y)) is None
    # a τ part that cancels exactly is no τ part
    flat = affine_form(((s, tau * x), (q, s - tau * x + y)), [q], (x, y), tau)
    assert flat is not None and flat.scalar is None and flat.scaled == ()


# ---------------------------------------------------------------------------
# differential: fused run-time-τ C vs the generic C
# ---------------------------------------------------------------------------


def _build(der, folder: Path, build: Path, config: SympyConfig) -> CompiledController:
    generate(der, folder, backend=config)
    return _load(folder, der, build)


def _load(folder: Path, der, build: Path) -> CompiledController:
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(folder.iterdir()))).hexdigest()
    lib = build_library(GeneratedSources(folder, der.problem.name, "sympy", digest), build)
    return CompiledController.from_library(lib, der)


def _disagreements(old: CompiledController, new: CompiledController, seed: int = 15,
                   n: int = 10) -> list:
    """Points (agent, t, τ (single integrator), x, v) where φ (and S) of the two differ by more than 1e-12
    relative (plus 1e-14 (1 + max |value|) for cancellations, tests/test_differential)."""
    p = new.problem
    rng = np.random.default_rng(seed)
    kinds = ["phi"] + (["S"] if p.dynamics == "double" else [])
    bad = []
    for _ in range(n):
        tau = float(rng.uniform(0.05, 5.0))
        o, w = ((old.with_params(tau=tau), new.with_params(tau=tau)) if p.dynamics == "single"
                else (old, new))
        for i in range(1, p.N + 1):
            t = float(rng.uniform(0, 20))
            x = rng.uniform(-3, 3, p.m)
            v = rng.uniform(-2, 2, p.m)
            for kind in kinds:
                a = getattr(o, kind)(i, t, x, v)
                b = getattr(w, kind)(i, t, x, v)
                tol = 1e-12 * np.abs(a) + 1e-14 * (1 + np.max(np.abs(a)))
                if not np.all(np.abs(a - b) <= tol):
                    bad.append((kind, i, t, tau, a, b))
    return bad


DIFF_CASES = SHIPPED + ["dense2_single", "dense6_single", "dense12_single", "nq6_single",
                        "harness_scale", "dense6"]


@pytest.mark.parametrize("case", DIFF_CASES)
def test_fused_tau_c_agrees_with_generic_c(case, tmp_path):
    der = derive(parse_spec(_text(case)))
    old = _build(der, tmp_path / "generic" / der.problem.name, tmp_path / "b_generic",
                 SympyConfig(structure=False))
    folder = tmp_path / "fused" / der.problem.name
    new = _build(der, folder, tmp_path / "b_fused", SympyConfig())
    text = (folder / f"{der.problem.name}.c").read_text()
    fused = der.problem.dynamics == "single" and all(
        constant_hessian(a.hessian) for a in der.agents) and not der.problem.parameters
    # the single integrator's φ with τ at run time is fused exactly when H_i is constant
    assert ("tau at run time" in text) == fused, case
    assert _disagreements(old, new) == []


def _perturb_first_coefficient(text: str, fname_part: str) -> str:
    """``text`` with the first numeric literal of the fused φ kernel's coefficients (a
    ``static const`` array's first entry, or the first literal of ``phi[0] = ...``)
    multiplied by 1 + 1e-9."""
    m = re.search(r"static const \w+_real \w*" + fname_part + r"\w*\[\d+\]\[\d+\] = \{\n  \{"
                  r"-?\w+_REAL_C\(([0-9.e+-]+)\)", text)
    if m is None:
        m = re.search(r"\n  phi\[0\] = [^;]*?_REAL_C\((\d+\.\d+(?:e[+-]?\d+)?)\)", text)
    assert m is not None
    lit = m.group(1)
    new = repr(float(lit) * (1 + 1e-9))
    return text[:m.start(1)] + new + text[m.end(1):]


@pytest.mark.parametrize("case", ["paper_single", "dense6_single"])
def test_the_differential_check_rejects_a_1e9_perturbation(case, tmp_path):
    der = derive(parse_spec(_text(case)))
    name = der.problem.name
    old = _build(der, tmp_path / "generic" / name, tmp_path / "b_generic",
                 SympyConfig(structure=False))
    folder = tmp_path / "fused" / name
    generate(der, folder, backend=SympyConfig())
    src = folder / f"{name}.c"
    src.write_text(_perturb_first_coefficient(src.read_text(), "_phi_agent"))
    bad = _disagreements(old, _load(folder, der, tmp_path / "b_fused"))
    assert bad and all(kind == "phi" for kind, *_ in bad)


def test_fused_tau_c_is_deterministic(tmp_path):
    der = derive(parse_spec(_text("dense6_single")))
    outs = []
    for k in range(2):
        folder = tmp_path / str(k)
        generate(der, folder, backend=SympyConfig())
        outs.append({p.name: p.read_bytes() for p in folder.iterdir()})
    assert outs[0] == outs[1]
    # τ⁰ and τ·(time terms) in one loop, and τ c_k and c_k' enter through the same
    # column H⁻¹ e_k: 6 columns (u[k] = cos_k + w_k τ sin_k), not 12
    assert b"dense6_phi_agent1_Wu[6][6]" in outs[0]["dense6.c"]
