"""Constant-Hessian structure of φ_i and S_i (issue 15): fused affine kernels.

For a cost whose Hessian H_i is constant (every quadratic cost, both paper examples),
∇f_i = H_i x + c_i(t), and the terms after Eq. (usingleswarm) and Eq. (uswarm) are
affine in the state with numeric coefficients:

* single integrator  φ_i = −τ x − H_i⁻¹(τ c_i + c_i')
* double integrator  φ_i = −v − H_i² x − H_i c_i − H_i⁻¹(c_i'' + c_i'),
  S_i = x + H_i⁻¹(c_i' + c_i)

(dH_i/dt = 0 and the H⁻¹H v cancellation of :func:`symbolic.derive.phi_double_terms`).
Nothing here re-derives these formulas: :func:`affine_form` reads the derivation's own
straight-line :class:`~symbolic.program.Program` (whose LDLᵀ factors are numbers when
H_i is) and propagates it as exact linear forms over the inputs (x, v) and the
run-time *atoms* u(t) — the distinct non-numeric products of the time-only parts
(``sin(2*t + 1)``, ``cos(2*t + 1)``, ...).  The result is the fused map

    out = W_x x + W_v v + W_u u(t) + d

with H⁻¹ and every matrix product (H², H⁻¹K, ...) folded at generation time into
exact rationals, printed once as correctly rounded literals of the scalar type.

Detection (:func:`constant_hessian`) treats any free symbol of H_i — x, t, or any
other symbol such as a run-time cost parameter — as non-constant; :func:`affine_form`
independently refuses (returns None) any program that is not affine in (x, v) with
numeric coefficients, so the generic CSE path (:mod:`codegen.sympy.body`) is the
fallback for everything else.

Emission (:func:`emit_affine`): each block of columns (x, v, u) with more than
``2 M`` nonzero coefficients is *dense*; when M >= ``SympyConfig.loop_min_m`` dense
blocks are applied by loops over ``static const`` arrays (of the scalar type) (column-major: axpys
of four columns at a time into a local accumulator, the sum order written out, so the
compiler may vectorise over rows without reassociating), everything else (diagonal blocks such as −v or −τ x, sparse
blocks, the offset) is unrolled.  Below the threshold every row is unrolled with
zero coefficients skipped.  The ops count is that of the printed code, loops
included (2 per dense-block entry, zeros too).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import sympy as sp
from flint import fmpq

from .body import build_body, count_ops
from .config import SympyConfig
from .printer import TvswarmC99Printer

_ONE = sp.S.One
_FONE = fmpq(1)


class _NotAffine(Exception):
    pass


def constant_hessian(hessian: sp.MatrixBase) -> bool:
    """H_i is a matrix of numbers: no x, no t and no other free symbol (a run-time
    cost parameter makes H_i an input, hence not constant)."""
    return not hessian.free_symbols and all(e.is_Number for e in hessian)


@dataclass(frozen=True)
class Affine:
    """``out[r] = Σ_c coef[r][c] · column_c + offset[r]``; the columns are ``inputs``
    (state symbols) followed by ``atoms`` (run-time scalars of t).  Coefficients are
    exact (Fractions)."""

    inputs: tuple[sp.Symbol, ...]
    atoms: tuple[sp.Expr, ...]
    coef: tuple[tuple[Fraction, ...], ...]
    offset: tuple[Fraction, ...]

    @property
    def columns(self) -> tuple[sp.Expr, ...]:
        return self.inputs + self.atoms

    def expressions(self) -> list[sp.Expr]:
        """The outputs as SymPy expressions (exact rational coefficients)."""
        cols = self.columns
        return [sp.Add(*[_rat(c) * s for c, s in zip(row, cols) if c], _rat(d))
                for row, d in zip(self.coef, self.offset)]


def _rat(q: Fraction) -> sp.Rational:
    return sp.Rational(q.numerator, q.denominator)


def _const(e: sp.Expr) -> fmpq:
    """An exact constant (no free symbols) as a FLINT rational (``fmpq``: the linear
    forms are propagated in it, ~10x faster than ``Fraction``; the result is converted
    to Fractions once); irrational constants at 40 digits (as the body builder's
    folding)."""
    if e.is_Rational:
        return fmpq(int(e.p), int(e.q))
    val = sp.Float(e.evalf(40), 40) if not e.is_Float else e
    if not val.is_Number or not val.is_real or not val.is_finite:
        raise _NotAffine
    return fmpq(*(int(k) for k in sp.Rational(val).as_numer_denom()))


class _Linearizer:
    """Linear forms {column: fmpq} of expressions over the inputs, the step
    symbols (substituted by their forms) and time atoms."""

    def __init__(self, inputs: Sequence[sp.Symbol]):
        self.inputs = set(inputs)
        self.forms: dict[sp.Symbol, dict] = {}
        self.live = set(inputs)
        self.memo: dict[sp.Basic, dict] = {}

    def add_step(self, sym: sp.Symbol, expr: sp.Expr) -> None:
        self.forms[sym] = self(expr)
        self.live.add(sym)

    def __call__(self, e: sp.Expr) -> dict:
        got = self.memo.get(e)
        if got is None:
            got = self._lin(e)
            self.memo[e] = got
        return got

    def _lin(self, e: sp.Expr) -> dict:
        if not isinstance(e, sp.Expr):
            raise _NotAffine
        fs = e.free_symbols
        if not fs:
            return {_ONE: _const(e)} if e != 0 else {}
        if not fs & self.live:
            return self._time(e)
        if e.is_Symbol:
            if e in self.forms:
                return self.forms[e]
            return {e: _FONE}
        if e.is_Add:
            return _sum(self(a) for a in e.args)
        if e.is_Mul:
            coef = _FONE
            live = []
            for f in e.args:
                if not f.free_symbols:
                    coef *= _const(f)
                elif f.free_symbols & self.live:
                    live.append(f)
                else:
                    raise _NotAffine     # a run-time factor times the state
            if len(live) != 1:
                raise _NotAffine
            return _scale(self(live[0]), coef)
        raise _NotAffine

    def _time(self, e: sp.Expr) -> dict:
        """A term free of the inputs: numeric coefficients times atoms."""
        if e.is_Add:
            return _sum(self._time(a) for a in e.args)
        if e.is_Mul:
            coef = _FONE
            rest = []
            for f in e.args:
                if f.free_symbols:
                    rest.append(f)
                else:
                    coef *= _const(f)
            if len(rest) == 1 and rest[0].is_Add:
                return _scale(self._time(rest[0]), coef)
            return {sp.Mul(*rest): coef}
        return {e: _FONE}


def _sum(forms) -> dict:
    out: dict = {}
    for f in forms:
        for k, c in f.items():
            s = out.get(k, 0) + c
            if s:
                out[k] = s
            else:
                out.pop(k, None)
    return out


def _scale(form: dict, c: fmpq) -> dict:
    if c == 1:
        return form
    if not c:
        return {}
    return {k: v * c for k, v in form.items()}


def affine_form(steps: Sequence[tuple[sp.Symbol, sp.Expr]], outputs: Sequence[sp.Expr],
                inputs: Sequence[sp.Symbol]) -> Affine | None:
    """The outputs of the program (``steps`` then ``outputs``) as one fused affine map
    of ``inputs`` and time atoms, or None if they are not affine in ``inputs`` with
    numeric coefficients (exact: no coefficient is rounded before printing)."""
    lin = _Linearizer(inputs)
    try:
        for sym, expr in steps:
            lin.add_step(sym, expr)
        forms = [lin(sp.sympify(e)) for e in outputs]
    except _NotAffine:
        return None
    inputs = tuple(inputs)
    atoms = sorted({k for f in forms for k in f if k is not _ONE and k not in lin.inputs},
                   key=sp.default_sort_key)
    cols = inputs + tuple(atoms)
    coef = tuple(tuple(_fraction(f.get(c)) for c in cols) for f in forms)
    offset = tuple(_fraction(f.get(_ONE)) for f in forms)
    return Affine(inputs, tuple(atoms), coef, offset)


def _fraction(q: fmpq | None) -> Fraction:
    return Fraction(0) if q is None else Fraction(int(q.p), int(q.q))


# ---------------------------------------------------------------------------
# emission
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AffineKernel:
    """C of one fused affine kernel: file-scope ``static const`` arrays, the body
    lines, its ops count and the C argument names it reads."""

    statics: str
    lines: tuple[str, ...]
    ops: int
    used: frozenset[str]
    loops: bool


def _blocks(aff: Affine, block_of: Mapping[sp.Symbol, str]) -> dict[str, list[int]]:
    """Column indices per block (state arrays by C name, atoms as ``u``)."""
    out: dict[str, list[int]] = {}
    for k, c in enumerate(aff.columns):
        out.setdefault(block_of.get(c, "u"), []).append(k)
    return out


def emit_affine(aff: Affine, fname: str, out: str, names: Mapping[sp.Symbol, str],
                config: SympyConfig, shared: dict[str, str] | None = None) -> AffineKernel:
    """C for ``out[r] = ...`` of the fused map (see the module docstring).  ``shared``
    maps the initialiser text of arrays already emitted (by other agents' kernels of the
    same file) to their names, so identical coefficient arrays are emitted once."""
    shared = {} if shared is None else shared
    I, M = config.indent, len(aff.coef)
    real = config.real                      # the C scalar type (``--scalar``)
    R = real.ctype
    # atoms: one CSE pool, every atom bound to a temporary
    atom_body = build_body((), list(aff.atoms), config) if aff.atoms else None
    temps = dict(names)
    lines: list[str] = []
    ops = 0
    atom_syms: list[sp.Symbol] = []
    if atom_body is not None:
        pr = TvswarmC99Printer({**names, **{s: s.name for s, _ in atom_body.assignments}},
                               real=real)
        k = len(atom_body.assignments)
        for s, e in atom_body.assignments:
            ctype = R if isinstance(e, sp.Expr) else "int"
            lines.append(f"{I}const {ctype} {s.name} = {pr.expr(e)};")
            temps[s] = s.name
        for e in atom_body.outputs:
            if e.is_Symbol:
                atom_syms.append(e)
                continue
            s = sp.Symbol(f"{config.temp_prefix}{k}")
            k += 1
            lines.append(f"{I}const {R} {s.name} = {pr.expr(e)};")
            temps[s] = s.name
            atom_syms.append(s)
        ops += atom_body.ops
    cols = list(aff.inputs) + atom_syms
    block_of = {s: names[s].split("[")[0] for s in aff.inputs}
    blocks = _blocks(aff, block_of)
    dense = set()
    if M >= config.loop_min_m:
        for b, idx in blocks.items():
            nnz = sum(1 for row in aff.coef for k in idx if row[k])
            if nnz > 2 * M:
                dense.add(b)
    loop_cols = {k for b in dense for k in blocks[b]}
    pr = TvswarmC99Printer(temps, real=real)
    used = {names[s].split("[")[0] for a in aff.atoms for s in a.free_symbols}
    for b, idx in blocks.items():
        if b != "u" and any(row[k] for row in aff.coef for k in idx):
            used.add(b)
    rows = []
    for r, (row, d) in enumerate(zip(aff.coef, aff.offset)):
        terms = [_rat(c) * cols[k] for k, c in enumerate(row) if c and k not in loop_cols]
        rows.append(sp.Add(*terms, _rat(d)))
    if not dense:
        for r, e in enumerate(rows):
            lines.append(f"{I}{out}[{r}] = {pr.expr(e)};")
            ops += count_ops(e)
        return AffineKernel("", tuple(lines), ops, frozenset(used), False)

    statics = []
    decl = [f"{I}{R} acc[{M}];"]
    if "u" in dense:
        decl.append(f"{I}{R} u[{len(blocks['u'])}];")
    decl.append(f"{I}int r, c;")
    lines = decl + lines
    if "u" in dense:
        for j, k in enumerate(blocks["u"]):
            lines.append(f"{I}u[{j}] = {pr.expr(cols[k])};")
    for r, e in enumerate(rows):
        lines.append(f"{I}acc[{r}] = {pr.expr(e)};")
        ops += count_ops(e)
    for b in sorted(dense):
        idx = blocks[b]
        body = ",\n".join(
            "  {" + ", ".join(real.literal(aff.coef[r][k]) for r in range(M)) + "}"
            for k in idx)
        key = f"[{len(idx)}][{M}] = {{\n{body}\n}};"
        arr = shared.get(key)
        if arr is None:
            arr = shared[key] = f"{fname}_W{b}"
            statics.append(f"/* {fname}: coefficient of {b}[c] in {out}[r] is {arr}[c][r] "
                           f"(fused at generation time) */\n"
                           f"static const {R} {arr}{key}\n")
        lines += _axpy_lines(I, arr, "u" if b == "u" else b, len(idx), M, R)
        ops += 2 * M * len(idx)
    lines += [f"{I}for (r = 0; r < {M}; ++r) {{", f"{I}{I}{out}[r] = acc[r];", f"{I}}}"]
    if not any(ln.lstrip().startswith("for (c = 0;") for ln in lines):
        lines = [f"{I}int r;" if ln == f"{I}int r, c;" else ln for ln in lines]
    return AffineKernel("\n".join(statics), tuple(lines), ops, frozenset(used), True)


GROUP = 4   #: columns per pass over the accumulator in the loop form


def _axpy_lines(I: str, arr: str, src: str, n: int, M: int, R: str = "double") -> list[str]:
    """acc[r] += Σ_c arr[c][r] src[c], ``GROUP`` columns per pass over acc (fewer loads
    and stores of acc; the sum order is written out, so no reassociation is needed
    for the compiler to vectorise over r), then the remaining columns one by one."""
    out = []
    full = n - n % GROUP
    if full:
        ws = ", ".join(f"w{g} = {src}[c + {g}]" if g else f"w0 = {src}[c]" for g in range(GROUP))
        terms = " + ".join(f"{arr}[c{'' if not g else f' + {g}'}][r] * w{g}" for g in range(GROUP))
        out += [f"{I}for (c = 0; c < {full}; c += {GROUP}) {{",
                f"{I}{I}const {R} {ws};",
                f"{I}{I}for (r = 0; r < {M}; ++r) {{",
                f"{I}{I}{I}acc[r] += {terms};",
                f"{I}{I}}}",
                f"{I}}}"]
    for c in range(full, n):
        out += [f"{I}for (r = 0; r < {M}; ++r) {{",
                f"{I}{I}acc[r] += {arr}[{c}][r] * {src}[{c}];",
                f"{I}}}"]
    return out
