"""Straight-line bodies of generated functions: one joint CSE pool per function.

:func:`build_body` takes the given assignments of a :class:`~symbolic.program.Program`
(its LDLᵀ steps) and the function's outputs and returns a :class:`Body`:
temporaries in a valid order, then the outputs, all in terms of the function's
arguments and the temporaries.

1. Constant sub-expressions that are not Rationals (``log(2)``, ``pi/3``,
   ``sqrt(2)``) are folded to one Float at ``constant_digits`` digits.
   The rewrite rules of :mod:`codegen.sympy.rewrite` then run over all of them
   (``tanh`` for sinh/cosh, one ``exp`` and the logistic e/(1 + e) for softplus
   forms); the temporaries they add join the given assignments.
2. ``sympy.cse`` runs once over the step right-hand sides *and* the outputs, with
   the step symbols left in place: the steps are given assignments, so CSE sees
   the factorisation as written instead of a substituted (and much larger) tree.
   CSE's replacements may mention step symbols and vice versa, so the union is
   ordered topologically by a depth-first walk from the outputs; assignments no
   output needs are dropped (the S program shares steps with φ, for example).
3. Trivial assignments (a temporary that is just a symbol or a number) are
   inlined.
4. Integer powers get an atomic base (a temporary, if needed) so the printer's
   ``b*b*b`` never repeats a compound expression; ``|n| > max_chain_power`` is
   built by repeated squaring.  The argument of ``sign`` is made atomic likewise.
5. Every temporary is renamed ``<prefix>0, <prefix>1, ...`` in assignment order,
   so the output does not depend on hash seeds or on the Program's own names.

``Body.ops`` (the "Total ops" of the generated docstring) counts, over all
right-hand sides and outputs after these passes, the operations as printed: one
per binary + - * /, per unary minus, per call (sin, sqrt, fabs, sgn ...) and per
comparison; ``b**n`` costs its multiplications (|n| - 1, plus one division for
n < 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import sympy as sp

from codegen import CodegenError

from .config import SympyConfig
from .rewrite import rewrite
from .walk import NodeMap


@dataclass(frozen=True)
class Body:
    assignments: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]
    ops: int

    def free_symbols(self) -> set[sp.Symbol]:
        temps = {s for s, _ in self.assignments}
        out: set[sp.Symbol] = set()
        for _, e in self.assignments:
            out |= e.free_symbols
        for e in self.outputs:
            out |= e.free_symbols
        return out - temps


# ---------------------------------------------------------------------------
# 1. constant folding
# ---------------------------------------------------------------------------


class _Folder(NodeMap):
    def __init__(self, digits: int):
        super().__init__()
        self.digits = digits

    def leaf(self, node: sp.Basic) -> sp.Basic:
        if node.is_Number:
            if node.is_Rational or node.is_Float:
                return node
            raise CodegenError(f"the derivation contains {node} (not a finite number)")
        if isinstance(node, sp.NumberSymbol):
            return sp.Float(node.evalf(self.digits), self.digits)
        if node is sp.I:
            raise CodegenError("the derivation is complex-valued (contains I)")
        return node

    def node(self, node: sp.Basic, args: tuple) -> sp.Basic:
        new = super().node(node, args)
        if isinstance(new, sp.Expr) and not new.is_Number and new.args \
                and all(a.is_Number for a in new.args):
            val = new.evalf(self.digits)
            if not val.is_Number or not val.is_real or not val.is_finite:
                raise CodegenError(f"constant {new} does not evaluate to a finite real number")
            return sp.Float(val, self.digits)
        return new


# ---------------------------------------------------------------------------
# 2. joint CSE with given assignments
# ---------------------------------------------------------------------------


def _cse_symbols(taken: set[str]) -> Iterable[sp.Symbol]:
    k = 0
    while True:
        name = f"_cse{k}"
        k += 1
        if name not in taken:
            yield sp.Symbol(name)


def _order(defs: dict[sp.Symbol, sp.Expr], rank: dict[sp.Symbol, int],
           roots: Sequence[sp.Expr]) -> list[sp.Symbol]:
    """Topological order of the definitions the roots need (depth-first from the
    roots, dependencies visited in ``rank`` order)."""
    order: list[sp.Symbol] = []
    state: dict[sp.Symbol, int] = {}  # 1 = on stack, 2 = emitted

    def deps(expr: sp.Expr) -> list[sp.Symbol]:
        return sorted((s for s in expr.free_symbols if s in defs), key=rank.__getitem__)

    for root in roots:
        for top in deps(root):
            if state.get(top) == 2:
                continue
            stack = [(top, iter(deps(defs[top])))]
            state[top] = 1
            while stack:
                sym, it = stack[-1]
                nxt = None
                for d in it:
                    st = state.get(d)
                    if st is None:
                        nxt = d
                        break
                    if st == 1:
                        raise CodegenError("cyclic assignments in a generated function")
                if nxt is None:
                    stack.pop()
                    state[sym] = 2
                    order.append(sym)
                else:
                    state[nxt] = 1
                    stack.append((nxt, iter(deps(defs[nxt]))))
    return order


# ---------------------------------------------------------------------------
# 4. atomic power bases
# ---------------------------------------------------------------------------


class _PowerPass(NodeMap):
    def __init__(self, config: SympyConfig, fresh):
        super().__init__()
        self.max_chain = config.max_chain_power
        self.fresh = fresh
        self.pending: list[tuple[sp.Symbol, sp.Expr]] = []
        self.atoms: dict[sp.Expr, sp.Symbol] = {}
        self.squares: dict[tuple[sp.Expr, int], sp.Expr] = {}

    def atomic(self, e: sp.Expr) -> sp.Expr:
        if e.is_Symbol or e.is_Number:
            return e
        s = self.atoms.get(e)
        if s is None:
            s = self.fresh()
            self.pending.append((s, e))
            self.atoms[e] = s
        return s

    def power(self, b: sp.Expr, n: int) -> sp.Expr:
        """b**n for n >= 1 by repeated squaring into temporaries."""
        if n <= self.max_chain:
            return sp.Pow(b, n)
        factors = []
        sq, bit, k = b, 1, n
        while k:
            if k & 1:
                factors.append(sq)
            k >>= 1
            if k:
                key = (b, bit * 2)
                nxt = self.squares.get(key)
                if nxt is None:
                    nxt = self.fresh()
                    self.pending.append((nxt, sp.Pow(sq, 2)))
                    self.squares[key] = nxt
                sq, bit = nxt, bit * 2
        return sp.Mul(*factors)

    def node(self, node: sp.Basic, args: tuple) -> sp.Basic:
        if isinstance(node, sp.Pow):
            b, ex = args
            if ex.is_Integer and abs(int(ex)) >= 2:
                n = int(ex)
                p = self.power(self.atomic(b), abs(n))
                return p if n > 0 else sp.Pow(p, -1)
            if ex.is_Rational and ex.q == 2 and abs(int(ex.p)) >= 3:
                return sp.Pow(self.atomic(b), ex)
            return node if args == node.args else sp.Pow(b, ex)
        if isinstance(node, sp.sign):
            return sp.sign(self.atomic(args[0]), evaluate=False)
        return super().node(node, args)


# ---------------------------------------------------------------------------
# the builder
# ---------------------------------------------------------------------------


def build_body(steps: Sequence[tuple[sp.Symbol, sp.Expr]], outputs: Sequence[sp.Expr],
               config: SympyConfig = SympyConfig()) -> Body:
    """One CSE pool for a function with given assignments ``steps`` and ``outputs``."""
    fold = _Folder(config.constant_digits)
    step_syms = [s for s, _ in steps]
    step_exprs = [fold(sp.sympify(e)) for _, e in steps]
    outs = [fold(sp.sympify(e)) for e in outputs]
    if config.rewrite:
        extra, done = rewrite(step_exprs + outs)
        step_exprs, outs = done[:len(step_exprs)], done[len(step_exprs):]
        step_syms = [s for s, _ in extra] + step_syms
        step_exprs = [e for _, e in extra] + step_exprs

    taken = {s.name for s in step_syms}
    for e in step_exprs + outs:
        taken |= {s.name for s in e.free_symbols}
    if config.cse and (step_exprs or outs):
        repl, reduced = sp.cse(step_exprs + outs, symbols=_cse_symbols(taken),
                               order="canonical", list=True)
    else:
        repl, reduced = [], step_exprs + outs
    red_steps, red_outs = reduced[:len(step_exprs)], reduced[len(step_exprs):]

    defs: dict[sp.Symbol, sp.Expr] = {}
    rank: dict[sp.Symbol, int] = {}
    for k, (s, e) in enumerate(zip(step_syms, red_steps)):
        defs[s], rank[s] = e, k
    for k, (s, e) in enumerate(repl):
        defs[s], rank[s] = e, len(step_syms) + k
    order = _order(defs, rank, red_outs)

    # 3. inline trivial assignments, 4. atomic power bases, 5. renaming
    counter = [0]
    final: list[tuple[sp.Symbol, sp.Expr]] = []

    def fresh() -> sp.Symbol:
        s = sp.Symbol(f"{config.temp_prefix}{counter[0]}")
        counter[0] += 1
        return s

    # Placeholder names first (renamed in order at the end): use Dummy to be safe.
    alias: dict[sp.Symbol, sp.Expr] = {}
    pw = _PowerPass(config, lambda: sp.Dummy("p"))
    staged: list[tuple[sp.Symbol, sp.Expr]] = []
    for s in order:
        e = defs[s].xreplace(alias) if alias else defs[s]
        if e.is_Symbol or e.is_Number:
            alias[s] = e
            continue
        e = pw(e)
        staged.extend(pw.pending)
        pw.pending.clear()
        staged.append((s, e))
    final_outs = []
    for e in red_outs:
        e = e.xreplace(alias) if alias else e
        e = pw(e)
        staged.extend(pw.pending)
        pw.pending.clear()
        final_outs.append(e)

    rename: dict[sp.Symbol, sp.Symbol] = {}
    for s, e in staged:
        rename[s] = fresh()
        final.append((rename[s], e.xreplace(rename)))
    final_outs = [e.xreplace(rename) for e in final_outs]
    ops = sum(count_ops(e) for _, e in final) + sum(count_ops(e) for e in final_outs)
    return Body(tuple(final), tuple(final_outs), int(ops))


def count_ops(e: sp.Basic) -> int:
    """Operations of ``e`` as the printer writes it (see the module docstring)."""
    n = 0
    stack = [e]
    while stack:
        node = stack.pop()
        if isinstance(node, sp.Mul):
            # x*y**-2 prints as x/(y*y): the division is the Mul's own operator
            n += len(node.args) - 1
            for a in node.args:
                if isinstance(a, sp.Pow) and a.exp.is_Rational and a.exp.is_negative:
                    stack.append(sp.Pow(a.base, -a.exp, evaluate=False))
                else:
                    stack.append(a)
            continue
        if isinstance(node, sp.Add):
            n += len(node.args) - 1
        elif isinstance(node, sp.Pow):
            ex = node.exp
            if ex.is_Integer:
                k = abs(int(ex))
                n += max(k - 1, 0) + (1 if ex < 0 else 0)
                stack.append(node.base)
                continue
            if ex.is_Rational and ex.q == 2:
                k = (abs(int(ex.p)) - 1) // 2
                n += 1 + k + (1 if ex < 0 else 0)
                stack.append(node.base)
                continue
            n += 1
        elif isinstance(node, sp.Piecewise):
            n += len(node.args) - 1
        elif isinstance(node, (sp.Function, sp.core.relational.Relational)):
            n += 1
        elif isinstance(node, (sp.And, sp.Or)):
            n += len(node.args) - 1
        elif isinstance(node, sp.Not):
            n += 1
        stack.extend(node.args)
    return n
