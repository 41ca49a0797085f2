"""Straight-line programs: terms that need H^{-1} are kept as a sequence of
assignments on common-subexpression symbols plus an output matrix.

Rather than forming a symbolic inverse of H (which explodes for m > 2), the solve
H y = b is written out as an LDL^T factorisation whose intermediate values are
bound to fresh symbols.  H is symmetric positive definite under Assumption (as1),
so LDL^T needs no pivoting.  Numeric entries fold at build time, so for a quadratic
cost (constant H) the program degenerates to explicit expressions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import sympy as sp
from flint import fmpq


@dataclass(frozen=True)
class Program:
    """``steps`` assign intermediate symbols in order; ``out`` is expressed in the
    free symbols and those intermediates."""

    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    out: sp.ImmutableMatrix

    @staticmethod
    def of(matrix: sp.MatrixBase) -> "Program":
        return Program((), sp.ImmutableMatrix(matrix))

    def explicit(self, max_ops: int = 20000) -> sp.ImmutableMatrix | None:
        """The output with every intermediate substituted, or None if that would
        exceed ``max_ops`` operations (a display aid, not used for evaluation).

        Each step's value is written out once, in program order (its expression with
        the earlier values substituted), and the output takes them all in one
        substitution: linear in the written-out size.  (Substituting the steps one at
        a time into the output and counting its operations after each made this
        quadratic: minutes for a dense m = 24 cost; the result is the same expression,
        tests/test_budget_symbolic.py.)  ``sp.count_ops`` of the output decides; on
        the way the swell is watched by tree sizes (:func:`_tree_size`, memoised on
        shared sub-expressions): a step value with more than :data:`SWELL` *
        ``max_ops`` nodes stops it."""
        if not self.steps:
            return self.out
        values: dict = {}
        sizes: dict = {}
        for sym, expr in self.steps:
            value = expr.xreplace(values)
            if _tree_size(value, sizes) > SWELL * max_ops:
                return None
            values[sym] = value
        out = self.out.xreplace(values)
        if sum(_tree_size(e, sizes) for e in out) > SWELL * max_ops or sp.count_ops(out) > max_ops:
            return None
        return sp.ImmutableMatrix(out)

    def evaluate(self, values: Mapping[sp.Symbol, sp.Expr], digits: int = 30) -> sp.ImmutableMatrix:
        """Exact (or ``digits``-precision) evaluation at a point: each step is
        substituted and evaluated in order, so the cost is linear in the program."""
        env = dict(values)
        for sym, expr in self.steps:
            env[sym] = _value(expr.xreplace(env), digits)
        return sp.ImmutableMatrix(self.out.xreplace(env).applyfunc(lambda e: _value(e, digits)))

    def subs(self, mapping: Mapping[sp.Symbol, sp.Expr]) -> "Program":
        """Substitute free symbols (e.g. the agent index); steps that become
        numbers or plain symbols are folded into later steps."""
        return subs_programs((self,), mapping)[0]

    def lambdify(self, args: Sequence[sp.Symbol]) -> Callable:
        """A NumPy function of ``args`` (scalars or equal-shape arrays) returning the
        output as a list of rows; steps are evaluated in order, so the cost stays
        linear in the program (no expression swell)."""
        fns = []
        known = list(args)
        for sym, expr in self.steps:
            fns.append(sp.lambdify(known, expr, "numpy"))
            known.append(sym)
        out = sp.lambdify(known, self.out.tolist(), "numpy")

        def f(*vals):
            env = list(vals)
            for fn in fns:
                env.append(fn(*env))
            return out(*env)

        return f

    def ops(self) -> int:
        return sum(sp.count_ops(e) for _, e in self.steps) + sp.count_ops(self.out)


def tree_ops(e, stop: int | None = None) -> int:
    """Operations of ``e`` read off its tree (an n-ary sum or product: n − 1, a power or
    a function: 1), each shared sub-expression counted at each use; counting stops once
    it passes ``stop``.  Linear in the tree, where ``sp.count_ops`` rebuilds numerators
    and denominators (``as_numer_denom``) at every node: most of the time of printing a
    log-sum-exp spec's terms went into it.  A display measure, not the C's operation
    count (codegen.sympy.body.count_ops)."""
    if isinstance(e, sp.MatrixBase):
        n = 0
        for x in e:
            n += tree_ops(x, None if stop is None else stop - n)
            if stop is not None and n > stop:
                break
        return n
    n = 0
    todo = [e]
    while todo:
        node = todo.pop()
        if not isinstance(node, sp.Basic) or node.is_Atom:
            continue
        n += len(node.args) - 1 if (node.is_Add or node.is_Mul) else 1
        if stop is not None and n > stop:
            return n
        todo.extend(node.args)
    return n


#: :meth:`Program.explicit` stops substituting once the tree has more than SWELL times
#: ``max_ops`` nodes (a tree has about 1-3 nodes per operation: x*y is 3 nodes, 1 op)
SWELL = 4


def _tree_size(e, memo: dict) -> int:
    """Nodes of ``e`` as a tree (shared sub-expressions counted at each use), memoised
    in ``memo`` on the sub-expressions: linear in the DAG, not in the tree."""
    got = memo.get(e)
    if got is not None:
        return got
    stack = [(e, False)]
    while stack:
        node, done = stack.pop()
        if node in memo:
            continue
        if done or not node.args:
            memo[node] = 1 + sum(memo[a] for a in node.args)
            continue
        stack.append((node, True))
        stack.extend((a, False) for a in node.args if a not in memo)
    return memo[e]


class Substitution:
    """``e.xreplace(mapping)`` (the same result: each changed node rebuilt as
    ``node.func(*args)``) with one memo over every expression it is applied to, so
    sub-expressions shared by several terms (∇f_i in φ_i's steps, in S_i's, in
    d∇f_i/dt ...) are rebuilt once.  ``bind`` adds a replacement; entries already in
    the memo must not depend on it (true for a program's step symbols, bound after the
    expressions that precede them)."""

    def __init__(self, mapping: Mapping[sp.Basic, sp.Basic]):
        self.rule = dict(mapping)
        self.memo: dict[sp.Basic, sp.Basic] = {}

    def bind(self, sym: sp.Symbol, value: sp.Basic) -> None:
        self.rule[sym] = value

    def __call__(self, e: sp.Basic) -> sp.Basic:
        got = self.rule.get(e)
        if got is not None:
            return got
        got = self.memo.get(e)
        if got is not None:
            return got
        if not e.args:
            return e
        args = tuple(self(a) for a in e.args)
        new = e if all(a is b for a, b in zip(args, e.args)) else e.func(*args)
        self.memo[e] = new
        return new

    def matrix(self, m: sp.MatrixBase) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(m.rows, m.cols, [self(x) for x in m])


def subs_programs(programs: Sequence[Program], mapping: Mapping[sp.Symbol, sp.Expr],
                  sub: "Substitution | None" = None) -> tuple[Program, ...]:
    """``tuple(p.subs(mapping) for p in programs)``, substituting steps that several
    programs share (the same tuple, e.g. φ_i and S_i of the double integrator) once;
    ``sub`` (a :class:`Substitution` of ``mapping``) may be shared with other terms."""
    done: dict[int, tuple[tuple, Substitution]] = {}
    out = []
    for prog in programs:
        got = done.get(id(prog.steps))
        if got is None:
            # a step folded into a number or symbol binds its symbol, which later
            # steps mention: a fresh memo per program (step symbols are unique to it)
            env = Substitution(mapping)
            if sub is not None:
                env.memo = dict(sub.memo)
            steps = []
            for sym, expr in prog.steps:
                new = env(expr)
                if new.is_Number or new.is_Symbol:
                    env.bind(sym, new)
                else:
                    steps.append((sym, new))
            got = done[id(prog.steps)] = (tuple(steps), env)
        steps, env = got
        out.append(Program(steps, env.matrix(prog.out)))
    return tuple(out)


def _value(e: sp.Expr, digits: int) -> sp.Expr:
    if e.is_Rational:
        return e
    return sp.N(e, digits)


class Binder:
    """Binds non-trivial expressions to fresh symbols ``_{tag}{k}``."""

    def __init__(self, tag: str, steps: list):
        self.tag = tag
        self.steps = steps

    def __call__(self, expr: sp.Expr) -> sp.Expr:
        expr = sp.sympify(expr) if not isinstance(expr, sp.Basic) else expr
        if expr.is_Number or expr.is_Symbol:
            return expr
        sym = sp.Symbol(f"_{self.tag}{len(self.steps)}", real=True)
        self.steps.append((sym, expr))
        return sym


def ldl_solver(H: sp.MatrixBase, bind: "Binder") -> Callable[[Sequence[sp.Expr]], list]:
    """Factor the symmetric matrix ``H`` as L D L^T, binding the factorisation's
    intermediates with ``bind``; return a function that solves H y = b for a new
    right-hand side (binding its own intermediates)."""
    m = H.rows
    numeric = _rational_ldl(H) if all(H[r, c].is_Rational for r in range(m)
                                      for c in range(r + 1)) else None
    if numeric is not None:
        L, D = numeric
    else:
        A = [[bind(H[r, c]) for c in range(r + 1)] for r in range(m)]
        L = [[sp.S.Zero] * m for _ in range(m)]
        D = [sp.S.Zero] * m
        for j in range(m):
            D[j] = bind(_minus_sum(A[j][j], [(L[j][k] ** 2, D[k]) for k in range(j)]))
            for r in range(j + 1, m):
                L[r][j] = bind(_minus_sum(A[r][j], [(L[r][k], L[j][k], D[k])
                                                    for k in range(j)]) / D[j])

    def solve(b: Sequence[sp.Expr]) -> list:
        z = []
        for r in range(m):
            z.append(bind(_minus_sum(b[r], [(L[r][k], z[k]) for k in range(r)])))
        y = [bind(z[r] / D[r]) for r in range(m)]
        x = [sp.S.Zero] * m
        for r in reversed(range(m)):
            x[r] = bind(_minus_sum(y[r], [(L[k][r], x[k]) for k in range(r + 1, m)]))
        return x

    return solve


def _minus_sum(a: sp.Expr, products: Sequence[tuple]) -> sp.Expr:
    """``a - sp.Add(*[sp.Mul(*p) for p in products])``, the same expression (−1
    distributes over the sum's terms, and a nested Add flattens) built with one Mul per
    term and one Add: the binary operators build each product twice and negate the whole
    sum term by term again, which made the symbolic LDLᵀ of a dense m = 24 Hessian twice
    as slow.  The factors are numbers and bound symbols (no Add, which a bare number
    would distribute over).  tests/test_lazy_derive.py checks the identity."""
    return sp.Add(a, *[sp.Mul(sp.S.NegativeOne, *p) for p in products])


def _rational_ldl(H: sp.MatrixBase):
    """(L, D) of the symbolic recurrence of :func:`ldl_solver` for a matrix of
    Rationals, computed in FLINT's exact rationals (the same numbers: exact arithmetic;
    a constant Hessian's factorisation is numbers, which the binder would not bind).
    None at a zero pivot: the symbolic path then gives SymPy's own zoo/nan."""
    m = H.rows
    A = [[fmpq(int(H[r, c].p), int(H[r, c].q)) for c in range(r + 1)] for r in range(m)]
    L = [[fmpq(0)] * m for _ in range(m)]
    D = [fmpq(0)] * m
    for j in range(m):
        D[j] = A[j][j] - sum((L[j][k] ** 2 * D[k] for k in range(j)), fmpq(0))
        if D[j] == 0:
            return None
        for r in range(j + 1, m):
            L[r][j] = (A[r][j] - sum((L[r][k] * L[j][k] * D[k] for k in range(j)), fmpq(0))) / D[j]

    def rat(q: fmpq) -> sp.Rational:
        return sp.Rational(int(q.p), int(q.q))

    return [[rat(q) for q in row] for row in L], [rat(q) for q in D]
