"""The logistic family in a product: e^{ju} (1 + e^u)^-k (and (1 + e^{-u})^-k) as
σ(u)^a σ(−u)^b, σ(u) = 1/(1 + e^{−u}) (exact identities: e^u/(1 + e^u) = σ(u),
1/(1 + e^u) = σ(−u)).  Structural matching only (no simplification): the derivatives
of softplus log(1 + e^u) as SymPy writes them, e.g. e^u/(1 + e^u)^2 = σ(u) σ(−u).
The interval code evaluates each group with u entering once (tight, as tanh), and
:func:`symbolic.convexity.uniform_modulus` bounds it by its peak a^a b^b / (a + b)^(a + b).
"""

from __future__ import annotations

import sympy as sp


def one_plus_exp(f):
    """(v, k) when ``f`` is (1 + e^v)^-k with k a positive integer, else None."""
    if f.is_Pow and f.exp.is_Integer and f.exp < 0 and f.base.is_Add \
            and len(f.base.args) == 2 and sp.S.One in f.base.args:
        other = f.base.args[0] if f.base.args[1] is sp.S.One else f.base.args[1]
        if isinstance(other, sp.exp):
            return other.args[0], int(-f.exp)
    return None


def logistic_groups(expr):
    """``(groups, rest)`` with ``expr`` = Π σ(u)^a σ(−u)^b (over ``groups``, a list of
    (u, a, b)) times Π ``rest``, or None when ``expr`` has no factor (1 + e^v)^-k."""
    factors = list(sp.Mul.make_args(expr))
    groups: dict = {}                     # u -> [a, b]
    rest = []
    for f in factors:
        vk = one_plus_exp(f)
        if vk is None:
            rest.append(f)
            continue
        v, k = vk
        if v in groups:
            groups[v][1] += k             # (1 + e^u)^-k = σ(−u)^k
        elif -v in groups:
            groups[-v][0] += k            # (1 + e^{−u})^-k = σ(u)^k
        else:
            groups[v] = [0, k]
    if not groups:
        return None
    left = []
    for f in rest:
        if isinstance(f, sp.exp):
            w = f.args[0]
            for u, ab in groups.items():
                j = next((j for j in range(1, ab[1] + 1) if w == j * u), None)
                if j is not None:         # e^{ju} σ(−u)^j = σ(u)^j
                    ab[0] += j
                    ab[1] -= j
                    break
                j = next((j for j in range(1, ab[0] + 1) if w == -j * u), None)
                if j is not None:         # e^{−ju} σ(u)^j = σ(−u)^j
                    ab[0] -= j
                    ab[1] += j
                    break
            else:
                left.append(f)
            continue
        left.append(f)
    return [(u, a, b) for u, (a, b) in groups.items()], left


def peak(a: int, b: int) -> sp.Rational:
    """max over real u of σ(u)^a σ(−u)^b: 1 if a or b is 0, else a^a b^b / (a + b)^(a + b)."""
    if a == 0 or b == 0:
        return sp.S.One
    return sp.Rational(a ** a * b ** b, (a + b) ** (a + b))
