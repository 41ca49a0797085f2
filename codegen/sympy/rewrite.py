"""Rewrite rules for non-quadratic kernels, run by the body builder before CSE
(:func:`codegen.sympy.body.build_body`), so one function's steps and outputs share
the rewritten atoms.

SymPy's derivatives of the usual smooth costs come in forms that cost more libm calls
and divisions than the same value needs:

* d/du log cosh u = sinh(u)/cosh(u), d²/du² = 1 − sinh(u)²/cosh(u)²: two libm calls
  and a division where one ``tanh`` does.  Rule: in any product,
  ``sinh(u)**p * cosh(u)**q`` with p > 0 > q (or p < 0 < q) becomes
  ``tanh(u)**±k * sinh(u)**(p∓k) * cosh(u)**(q±k)`` with k = min(|p|, |q|).
* d/du log(1 + e^u) = e^u/(1 + e^u) (the logistic σ(u)), d²/du² = σ − e^{2u}/(1 + e^u)²:
  a second ``exp`` of 2u where e^u is at hand.  Rules:

  - exponentials of the same core u with integer-related Rational coefficients
    (``exp(2*u)``, ``exp(-u)``, ``exp(u/2)``...) become integer powers of one
    temporary E = exp(c₀ u), c₀ the coefficient of least magnitude present (|k| <= 8);
  - in any product, ``E**p * (1 + E)**q`` with p > 0 > q becomes
    ``L**k * E**(p-k) * (1 + E)**(q+k)`` with k = min(p, −q) and L = E/(1 + E) one more
    temporary, so (e/(1 + e))² costs one multiplication.

A rule applies only where the result is the same real number (the identities are
exact; the printed C differs from the original by round-off only, checked against
exact SymPy by the differential tests).  New temporaries are returned as given
assignments, the body builder orders and names them with the others.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Sequence

import sympy as sp

from .walk import NodeMap

#: largest |k| for which exp(k c₀ u) is printed as a power of exp(c₀ u)
MAX_EXP_POWER = 8


def _exp_core(arg: sp.Expr) -> tuple[sp.Rational, sp.Expr]:
    """(c, u) with arg = c*u, c Rational, u without a Rational content or a leading minus."""
    if arg.is_Add:
        c, u = arg.primitive()
    else:
        c, u = arg.as_coeff_Mul()
    if not c.is_Rational:
        return sp.S.One, arg
    if u.could_extract_minus_sign():
        c, u = -c, -u
    return c, u


def _bases(nodes) -> dict[sp.Expr, sp.Rational]:
    """core u -> c₀ for the exp() cores worth a shared temporary: two or more
    coefficients, each an integer multiple (|k| <= MAX_EXP_POWER) of the smallest."""
    groups: dict[sp.Expr, set] = defaultdict(set)
    for e in nodes:
        c, u = _exp_core(e.args[0])
        groups[u].add(c)
    out = {}
    for u, cs in groups.items():
        c0 = min(cs, key=lambda c: (abs(c), bool(c.is_negative)))
        if len(cs) >= 2 and all((c / c0).is_Integer and abs(c / c0) <= MAX_EXP_POWER for c in cs):
            out[u] = c0
    return out


class _Rewriter(NodeMap):
    def __init__(self, exps, logistic_bases):
        super().__init__()
        self.exp_base = _bases(exps)
        self.temps: dict[sp.Expr, sp.Symbol] = {}     # defining expression -> temporary
        self.steps: list[tuple[sp.Symbol, sp.Expr]] = []
        self.exp_temps: set[sp.Symbol] = set()        # the temporaries E = exp(c₀ u)
        self.logistic_bases = logistic_bases

    def temp(self, value: sp.Expr) -> sp.Symbol:
        s = self.temps.get(value)
        if s is None:
            s = sp.Dummy("rw")
            self.temps[value] = s
            self.steps.append((s, value))
        return s

    def node(self, node: sp.Basic, args: tuple) -> sp.Basic:
        if isinstance(node, sp.exp):
            return self._exp(args[0])
        if isinstance(node, sp.Mul):
            return self._mul(node, args)
        return super().node(node, args)

    def _exp(self, arg: sp.Expr) -> sp.Expr:
        c, u = _exp_core(arg)
        c0 = self.exp_base.get(u)
        if c0 is None and sp.exp(arg) not in self.logistic_bases:
            return sp.exp(arg)
        if c0 is None:
            c0 = c
        E = self.temp(sp.exp(c0 * u))
        self.exp_temps.add(E)
        k = int(c / c0)
        return E if k == 1 else sp.Pow(E, k)

    def _mul(self, node, args) -> sp.Expr:
        powers: dict[sp.Expr, sp.Expr] = {}
        for a in args:
            b, ex = a.as_base_exp()
            powers[b] = powers.get(b, sp.S.Zero) + ex
        changed = False
        for b in list(powers):
            if isinstance(b, sp.sinh):
                changed |= self._tanh(powers, b.args[0])
            elif b in self.exp_temps:
                changed |= self._logistic(powers, b)
        if not changed:
            return node if args == node.args else sp.Mul(*args)
        return sp.Mul(*(sp.Pow(b, ex) for b, ex in powers.items() if ex != 0))

    @staticmethod
    def _tanh(powers, u) -> bool:
        p, q = powers.get(sp.sinh(u), sp.S.Zero), powers.get(sp.cosh(u), sp.S.Zero)
        if not (p.is_Integer and q.is_Integer) or p * q >= 0:
            return False
        k = min(abs(p), abs(q)) * (1 if p > 0 else -1)
        powers[sp.sinh(u)], powers[sp.cosh(u)] = p - k, q + k
        powers[sp.tanh(u)] = powers.get(sp.tanh(u), sp.S.Zero) + k
        return True

    def _logistic(self, powers, E) -> bool:
        one_plus = 1 + E
        p, q = powers.get(E, sp.S.Zero), powers.get(one_plus, sp.S.Zero)
        if not (p.is_Integer and q.is_Integer) or p <= 0 or q >= 0:
            return False
        k = min(p, -q)
        L = self.temp(E / one_plus)
        powers[E], powers[one_plus] = p - k, q + k
        powers[L] = powers.get(L, sp.S.Zero) + k
        return True


def _nodes(exprs) -> set[sp.Basic]:
    """Every distinct sub-expression of ``exprs`` (a walk of the DAG, each node once)."""
    seen: set[sp.Basic] = set()
    stack = list(exprs)
    while stack:
        node = stack.pop()
        if node not in seen:
            seen.add(node)
            stack.extend(node.args)
    return seen


def _logistic_exps(nodes) -> set[sp.Expr]:
    """exp(u) nodes that occur as ``1 + exp(u)`` raised to a negative power."""
    out = set()
    for node in nodes:
        if isinstance(node, sp.Pow) and node.exp.is_negative and node.base.is_Add \
                and len(node.base.args) == 2 and sp.S.One in node.base.args:
            other = node.base.args[1] if node.base.args[0] == 1 else node.base.args[0]
            if isinstance(other, sp.exp):
                out.add(other)
    return out


def rewrite(exprs: Sequence[sp.Expr]) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """(new given assignments, the rewritten ``exprs``) by the rules of the module
    docstring; the assignments come in dependency order (a temporary is defined from
    the arguments and earlier ones)."""
    nodes = _nodes(exprs)
    exps = [n for n in nodes if isinstance(n, sp.exp)]
    if not exps and not any(isinstance(n, sp.sinh) for n in nodes):
        return [], list(exprs)
    rw = _Rewriter(exps, _logistic_exps(nodes))
    out = [rw(e) for e in exprs]
    return rw.steps, out
