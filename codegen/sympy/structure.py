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
With τ a run-time value (``--constants runtime``) the single integrator's φ_i is
exactly affine in τ: ``affine_form(..., scalar=TAU)`` carries each coefficient as an
exact polynomial of degree <= 1 in τ (refusing τ², 1/τ, τ inside a function), giving

    out = W⁰ col + d⁰ + τ (W¹ col + d¹).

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
zero coefficients skipped.  With τ, an unrolled row prints as ``a0 + prm_tau*(a1)``
and a dense block of the τ¹ part reads a local array of τ times its columns (the time
terms of both parts share one ``u`` array when both are dense).  Dense time-term
columns with exactly proportional coefficient vectors share one array column, the local
array holding their combination (:func:`_proportional`).  The ops count is that
of the printed code, loops included (2 per dense-block entry, zeros too) and the
multiplies by τ filling local arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import sympy as sp
from flint import fmpq, fmpz, fmpz_mat

from .body import build_body, count_ops
from .config import SympyConfig
from codegen.c.printer import TvswarmC99Printer
from codegen.c.real import Real

_ONE = sp.S.One
_FONE = fmpq(1)
_ZONE = fmpz(1)
_ZZERO = fmpz(0)


class _NotAffine(Exception):
    pass


def constant_hessian(hessian: sp.MatrixBase) -> bool:
    """H_i is a matrix of numbers: no x, no t and no other free symbol (a run-time
    cost parameter makes H_i an input, hence not constant)."""
    return not hessian.free_symbols and all(e.is_Number for e in hessian)


@dataclass(frozen=True)
class Affine:
    """``out[r] = Σ_c coef[r][c] · column_c + offset[r]
    + scalar · (Σ_c scaled[r][c] · column_c + scaled_offset[r])``; the columns are
    ``inputs`` (state symbols) followed by ``atoms`` (run-time scalars of t).
    Coefficients are exact (Fractions).  ``scalar`` is None (and ``scaled`` empty)
    unless some coefficient depends on the run-time scalar (τ of Eq. usingleswarm
    with run-time constants)."""

    inputs: tuple[sp.Symbol, ...]
    atoms: tuple[sp.Expr, ...]
    coef: tuple[tuple[Fraction, ...], ...]
    offset: tuple[Fraction, ...]
    scalar: sp.Symbol | None = None
    scaled: tuple[tuple[Fraction, ...], ...] = ()
    scaled_offset: tuple[Fraction, ...] = ()

    @property
    def columns(self) -> tuple[sp.Expr, ...]:
        return self.inputs + self.atoms

    def expressions(self) -> list[sp.Expr]:
        """The outputs as SymPy expressions (exact rational coefficients)."""
        cols = self.columns

        def part(row, d):
            return sp.Add(*[_rat(c) * s for c, s in zip(row, cols) if c], _rat(d))

        out = [part(row, d) for row, d in zip(self.coef, self.offset)]
        if self.scalar is not None:
            out = [e + self.scalar * part(row, d)
                   for e, row, d in zip(out, self.scaled, self.scaled_offset)]
        return out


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
    """Pass 1 of :func:`affine_form`: each expression as a *local* linear form
    ``{(ref, k): fmpq}`` — ``ref`` an input, an earlier step symbol (not substituted:
    the composition is pass 2's, in FLINT row vectors), a time atom or ``_ONE`` — times
    ``scalar**k`` (k = 0, 1: the run-time scalar, e.g. τ, may multiply a term once,
    never sit in a denominator or inside a function)."""

    def __init__(self, inputs: Sequence[sp.Symbol], scalar: sp.Symbol | None = None):
        self.inputs = set(inputs)
        self.steps: set[sp.Symbol] = set()
        self.live = set(inputs)
        self.scalar = scalar
        self.memo: dict[sp.Basic, dict] = {}

    def add_step(self, sym: sp.Symbol, expr: sp.Expr) -> dict:
        form = self(expr)
        self.steps.add(sym)
        self.live.add(sym)
        return form

    def __call__(self, e: sp.Expr) -> dict:
        got = self.memo.get(e)
        if got is None:
            got = self._lin(e)
            self.memo[e] = got
        return got

    def _power(self, f: sp.Expr) -> int | None:
        """k if the factor ``f`` is ``scalar**k`` (k a positive integer), else None;
        any other factor containing the scalar is refused."""
        s = self.scalar
        if s is None or s not in f.free_symbols:
            return None
        if f == s:
            return 1
        if f.is_Pow and f.base == s and f.exp.is_Integer and f.exp > 0:
            return int(f.exp)
        raise _NotAffine      # the scalar in a denominator or a function

    def _lin(self, e: sp.Expr) -> dict:
        if not isinstance(e, sp.Expr):
            raise _NotAffine
        fs = e.free_symbols
        if not fs:
            return {(_ONE, 0): _const(e)} if e != 0 else {}
        if not fs & self.live:
            return self._time(e)
        if e.is_Symbol:
            return {(e, 0): _FONE}
        if e.is_Add:
            return _sum(self(a) for a in e.args)
        if e.is_Mul:
            coef, deg = _FONE, 0
            live = []
            for f in e.args:
                if not f.free_symbols:
                    coef *= _const(f)
                elif f.free_symbols & self.live:
                    live.append(f)
                else:
                    k = self._power(f)
                    if k is None:
                        raise _NotAffine     # a run-time factor times the state
                    deg += k
            if len(live) != 1:
                raise _NotAffine
            return _scale(self(live[0]), coef, deg)
        raise _NotAffine

    def _time(self, e: sp.Expr) -> dict:
        """A term free of the inputs and steps: numeric coefficients times atoms (and
        the scalar's powers)."""
        if e.is_Add:
            return _sum(self._time(a) for a in e.args)
        if e.is_Mul:
            coef, deg = _FONE, 0
            rest = []
            for f in e.args:
                if not f.free_symbols:
                    coef *= _const(f)
                    continue
                k = self._power(f)
                if k is None:
                    rest.append(f)
                else:
                    deg += k
            if not rest:
                return _scale({(_ONE, 0): _FONE}, coef, deg)
            if len(rest) == 1 and rest[0].is_Add:
                return _scale(self._time(rest[0]), coef, deg)
            return _scale({(sp.Mul(*rest), 0): _FONE}, coef, deg)
        k = self._power(e)
        if k is not None:
            return _scale({(_ONE, 0): _FONE}, _FONE, k)
        return {(e, 0): _FONE}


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


def _scale(form: dict, c: fmpq, deg: int = 0) -> dict:
    if not c:
        return {}
    if deg:
        if any(k + deg > 1 for _, k in form):
            raise _NotAffine          # scalar**2 or higher: not affine in it
        return {(r, k + deg): v * c for (r, k), v in form.items()}
    if c == 1:
        return form
    return {k: v * c for k, v in form.items()}


def affine_form(steps: Sequence[tuple[sp.Symbol, sp.Expr]], outputs: Sequence[sp.Expr],
                inputs: Sequence[sp.Symbol], scalar: sp.Symbol | None = None) -> Affine | None:
    """The outputs of the program (``steps`` then ``outputs``) as one fused affine map
    of ``inputs`` and time atoms, or None if they are not affine in ``inputs`` with
    numeric coefficients (exact: no coefficient is rounded before printing).

    ``scalar`` (τ of Eq. usingleswarm with run-time constants): a run-time scalar the
    coefficients may depend on *affinely* — the result is then ``W0 col + d0 +
    scalar (W1 col + d1)``, still exact; a product of two terms that carry the scalar,
    the scalar in a denominator or inside a function is refused (None).
    (:class:`AffineProgram` keeps the linearized steps for several output sets.)"""
    return AffineProgram(steps, inputs, scalar).map(outputs)


class AffineProgram:
    """The steps of a straight-line program linearized once, for the maps of several
    output sets that share them (φ_i and S_i of the double integrator share one
    Program's steps).

    Pass 1 reads each step once into a local form over earlier steps (:class:`_Linearizer`);
    pass 2 composes them as dense FLINT integer row vectors over a common denominator
    (:func:`_compose`: one C call per step reference instead of one Python operation,
    and one gcd, per coefficient)."""

    def __init__(self, steps: Sequence[tuple[sp.Symbol, sp.Expr]], inputs: Sequence[sp.Symbol],
                 scalar: sp.Symbol | None = None):
        self.inputs = tuple(inputs)
        self.scalar = scalar
        self._lin = lin = _Linearizer(inputs, scalar)
        self._vecs: dict | None = None      # None: the steps are not affine
        try:
            local = [(sym, lin.add_step(sym, expr)) for sym, expr in steps]
        except _NotAffine:
            return
        found = dict.fromkeys(r for _, form in local for r, _ in form
                              if r is not _ONE and r not in lin.inputs and r not in lin.steps)
        self._cols = self.inputs + tuple(found)         # internal order (sorted in map)
        self._col = {c: k for k, c in enumerate(self._cols)}
        self._n = n = len(self._cols) + 1               # the last column: the constant 1
        self._col[_ONE] = n - 1
        vecs: dict[sp.Symbol, tuple] = {}   # step -> (τ⁰ row, τ¹ row); a row: None = 0
        try:
            for sym, form in local:
                vecs[sym] = _compose(form, vecs, self._col, n)
        except _NotAffine:
            return
        self._vecs = vecs

    def map(self, outputs: Sequence[sp.Expr]) -> Affine | None:
        """The outputs as one :class:`Affine` (atoms: those with a nonzero coefficient,
        sorted by ``sympy.default_sort_key``), or None if not affine."""
        if self._vecs is None:
            return None
        lin, col, n = self._lin, self._col, self._n
        try:
            out_local = [lin(sp.sympify(e)) for e in outputs]
        except _NotAffine:
            return None
        extra = dict.fromkeys(r for form in out_local for r, _ in form
                              if r not in col and r not in lin.steps)
        where = {a: n + j for j, a in enumerate(extra)}
        parts: list[list[list[Fraction]]] = [[], []]
        scaled = False
        try:
            for form in out_local:
                known = {key: c for key, c in form.items() if key[0] not in where}
                rows = _compose(known, self._vecs, col, n)
                scaled = scaled or rows[1] is not None
                for deg in (0, 1):
                    full = _row_fractions(rows[deg], n) + [Fraction(0)] * len(extra)
                    for (r, k), c in form.items():
                        if r in where and k == deg:
                            full[where[r]] += Fraction(int(c.p), int(c.q))
                    scaled = scaled or deg == 1 and any(full[n:])
                    parts[deg].append(full)
        except _NotAffine:
            return None
        if not scaled:
            parts[1] = []
        cols = self._cols + tuple(extra)
        ni = len(self.inputs)
        atoms = sorted((k for k in list(range(ni, n - 1)) + list(range(n, n + len(extra)))
                        if any(row[k] for part in parts for row in part)),
                       key=lambda k: sp.default_sort_key(cols[k if k < n else k - 1]))
        keep = list(range(ni)) + atoms

        def table(part):
            return (tuple(tuple(row[k] for k in keep) for row in part),
                    tuple(row[n - 1] for row in part))

        atoms_t = tuple(cols[k if k < n else k - 1] for k in atoms)
        coef, offset = table(parts[0])
        if not parts[1]:
            return Affine(self.inputs, atoms_t, coef, offset)
        return Affine(self.inputs, atoms_t, coef, offset, self.scalar, *table(parts[1]))


def _compose(form: dict, vecs: dict, col: dict, n: int) -> tuple:
    """The (τ⁰, τ¹) rows of a local form: ``Σ c · row(step) + direct columns``.  A row
    is ``(numerators, denominator)`` — an ``fmpz_mat`` 1 × n and one ``fmpz`` — or None
    (zero): each term is one C-level integer axpy scaled to the common denominator
    (no gcd per coefficient); the sum is reduced by its content once."""
    terms: list[list] = [[], []]            # per degree: (numerators, p, q·d)
    direct: list[list] = [[], []]           # per degree: (column, fmpq)
    for (ref, k), c in form.items():
        got = vecs.get(ref)
        if got is None:
            if ref not in col:
                raise _NotAffine            # a step symbol used before its step
            direct[k].append((col[ref], c))
            continue
        for deg, row in ((k, got[0]), (k + 1, got[1])):
            if row is None:
                continue
            if deg > 1:
                raise _NotAffine            # the scalar times a step that carries it
            terms[deg].append((row[0], c.p, c.q * row[1]))
    return _row(terms[0], direct[0], n), _row(terms[1], direct[1], n)


def _row(terms: list, direct: list, n: int):
    """``Σ p/q · numerators + direct`` as a reduced row (None if exactly zero)."""
    if not terms and not direct:
        return None
    den = _ZONE
    for _, _, q in terms:
        den = den.lcm(q)
    for _, c in direct:
        den = den.lcm(c.q)
    acc = None
    for num, p, q in terms:
        t = num * (p * (den // q))
        acc = t if acc is None else acc + t
    if direct:
        entries = [_ZZERO] * n
        for j, c in direct:
            entries[j] += c.p * (den // c.q)
        t = fmpz_mat(1, n, entries)
        acc = t if acc is None else acc + t
    if not any(acc.entries()):
        return None
    g = den
    for e in acc.entries():
        if e:
            g = g.gcd(e)
            if g == 1:
                break
    if g != 1:
        acc, den = acc / g, den // g
    return acc, den


def _row_fractions(row, n: int) -> list[Fraction]:
    if row is None:
        return [Fraction(0)] * n
    d = int(row[1])
    return [Fraction(int(e), d) for e in row[0].entries()]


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


def _blocks(aff: Affine, block_of: Mapping[sp.Symbol, str]) -> dict[str, list[tuple[int, int]]]:
    """Columns ``(degree in the scalar, index)`` per block: the state arrays by C name
    (every column of the array: a dense block's loop reads it in place), the atoms as
    ``u`` (the columns with a coefficient in that degree: ``u`` is a local array);
    degree 1 (the scalar's part) as ``tau_x``, ``tau_v``, ``tau_u``: local arrays of
    the scalar times the column, again only the columns it has a coefficient for."""
    out: dict[str, list[tuple[int, int]]] = {}
    for deg, mat in _parts(aff):
        for k, c in enumerate(aff.columns):
            b = block_of.get(c, "u")
            if deg == 0 and b != "u" or any(row[k] for row in mat):
                out.setdefault(b if deg == 0 else f"tau_{b}", []).append((deg, k))
    return out


def _parts(aff: Affine) -> list[tuple[int, tuple]]:
    return [(0, aff.coef)] + ([(1, aff.scaled)] if aff.scalar is not None else [])


def emit_affine(aff: Affine, fname: str, out: str, names: Mapping[sp.Symbol, str],
                config: SympyConfig, shared: dict[str, str] | None = None, *,
                real: Real) -> AffineKernel:
    """C for ``out[r] = ...`` of the fused map (see the module docstring).  ``shared``
    maps the initialiser text of arrays already emitted (by other agents' kernels of the
    same file) to their names, so identical coefficient arrays are emitted once.
    With a run-time scalar (``aff.scalar``, named in ``names``, e.g. ``prm_tau``) an
    unrolled row prints as ``a0 + prm_tau*(a1)``; a dense block of its part reads a
    local array of ``prm_tau`` times the columns (one multiply per column)."""
    shared = {} if shared is None else shared
    I, M = config.indent, len(aff.coef)
    R = real.ctype                          # the spec's real type (codegen.c.real)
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
    mats = dict(_parts(aff))
    dense = set()
    if M >= config.loop_min_m:
        for b, idx in blocks.items():
            nnz = sum(1 for row in range(M) for deg, k in idx if mats[deg][row][k])
            if nnz > 2 * M:
                dense.add(b)
    if {"u", "tau_u"} <= dense:       # one local array, one pass over acc for all atoms
        blocks["u"] = blocks["u"] + blocks.pop("tau_u")
        dense.discard("tau_u")
    loop_cols = {dk for b in dense for dk in blocks[b]}
    pr = TvswarmC99Printer(temps, real=real)
    used = {names[s].split("[")[0] for a in aff.atoms for s in a.free_symbols}
    for b, idx in blocks.items():
        if not b.endswith("u") and any(mats[deg][row][k] for row in range(M) for deg, k in idx):
            used.add(b.removeprefix("tau_"))
    tau = aff.scalar
    if tau is not None and (any(c for row in aff.scaled for c in row) or any(aff.scaled_offset)):
        used.add(names[tau])

    def part(deg, r, d):
        return sp.Add(*[_rat(c) * cols[k] for k, c in enumerate(mats[deg][r])
                        if c and (deg, k) not in loop_cols], _rat(d))

    rows = [part(0, r, d) for r, d in enumerate(aff.offset)]
    if tau is not None:
        rows = [e + tau * part(1, r, d) for (r, d), e in zip(enumerate(aff.scaled_offset), rows)]
    if not dense:
        for r, e in enumerate(rows):
            lines.append(f"{I}{out}[{r}] = {pr.expr(e)};")
            ops += count_ops(e)
        return AffineKernel("", tuple(lines), ops, frozenset(used), False)

    statics = []
    # each dense block's columns; the time terms' columns whose coefficient vectors are
    # exactly proportional (φ_i of the single integrator: τ c_k and c_k' both enter
    # through H⁻¹ e_k) share one entry, the local array holding their combination
    groups = {b: (_proportional(blocks[b], mats, M) if b in ("u", "tau_u")
                  else [[(deg, k, Fraction(1))] for deg, k in blocks[b]]) for b in dense}
    decl = [f"{I}{R} acc[{M}];"]
    local = sorted(dense - {"x", "v"})
    for b in local:
        decl.append(f"{I}{R} {b}[{len(groups[b])}];")
    decl.append(f"{I}int r, c;")
    lines = decl + lines
    for b in local:
        for j, group in enumerate(groups[b]):
            val = sp.Add(*[_rat(w) * (cols[k] if deg == 0 else tau * cols[k])
                           for deg, k, w in group])
            lines.append(f"{I}{b}[{j}] = {pr.expr(val)};")
            ops += count_ops(val)
    for r, e in enumerate(rows):
        lines.append(f"{I}acc[{r}] = {pr.expr(e)};")
        ops += count_ops(e)
    for b in sorted(dense):
        idx = [g[0] for g in groups[b]]
        body = ",\n".join(
            "  {" + ", ".join(real.literal(mats[deg][r][k]) for r in range(M)) + "}"
            for deg, k, _ in idx)
        key = f"[{len(idx)}][{M}] = {{\n{body}\n}};"
        arr = shared.get(key)
        if arr is None:
            arr = shared[key] = f"{fname}_W{b}"
            what = (f"{b}[c]" if all(len(g) == 1 and g[0][0] == 0 for g in groups[b]) else
                    f"{b}[c] (tau times a column of {b[4:]})" if b.startswith("tau_") else
                    f"{b}[c] (time terms, or tau times them, summed where their "
                    f"coefficients are proportional)")
            statics.append(f"/* {fname}: coefficient of {what} in {out}[r] is {arr}[c][r] "
                           f"(fused at generation time) */\n"
                           f"static const {R} {arr}{key}\n")
        lines += _axpy_lines(I, arr, b, len(idx), M, R)
        ops += 2 * M * len(idx)
    lines += [f"{I}for (r = 0; r < {M}; ++r) {{", f"{I}{I}{out}[r] = acc[r];", f"{I}}}"]
    if not any(ln.lstrip().startswith("for (c = 0;") for ln in lines):
        lines = [f"{I}int r;" if ln == f"{I}int r, c;" else ln for ln in lines]
    return AffineKernel("\n".join(statics), tuple(lines), ops, frozenset(used), True)


def _proportional(idx: list[tuple[int, int]], mats: dict, M: int) -> list[list[tuple]]:
    """The columns ``(degree, index)`` grouped by exactly proportional coefficient
    vectors (over the rows, in that degree's matrix): ``[(deg, k, w), ...]`` per group,
    the first column's own vector kept (w = 1) and each other column's w its exact ratio
    to it, so that Σ_g W_g col_g = W_first (Σ_g w_g col_g).  Groups in order of their
    first column."""
    out: dict[tuple, list[tuple]] = {}
    for deg, k in idx:
        vec = [mats[deg][r][k] for r in range(M)]
        piv = next(v for v in vec if v)
        key = tuple(v / piv for v in vec)
        group = out.get(key)
        if group is None:
            out[key] = [(deg, k, Fraction(1), piv)]
        else:
            group.append((deg, k, piv / group[0][3], piv))
    return [[(deg, k, w) for deg, k, w, _ in g] for g in out.values()]


GROUP = 4   #: columns per pass over the accumulator in the loop form


def _axpy_lines(I: str, arr: str, src: str, n: int, M: int, R: str) -> list[str]:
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
