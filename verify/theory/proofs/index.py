"""Agents that share the spec's ``cost`` checked once, with the agent index i a symbol.

A spec gives one cost expression with i free (shared by every agent without an
``[agent.K]`` table) and possibly own costs for some agents.  A per-agent statement of
the theorems' hypotheses — the premise ∇f_i = σx_i + g_i(t) with one σ (Theorems
theoremswarm and theoremswarmdouble) and its consequence H_i = H_j — is checked here
once on the shared cost's Hessian H(i), i = :data:`symbolic.derive.AGENT_INDEX` (a
positive-integer symbol, 1 ≤ i ≤ N), and separately for each agent with its own cost:

* H(i) − H(1) reduces to 0 as an expression in i (an identity in i holds in particular
  for every integer 1 ≤ i ≤ N, so all agents sharing the cost have the Hessian H(1));
* ∂H(i)/∂x_k and ∂H(i)/∂t reduce to 0 (H does not depend on the state or on t);
* H(1) is a multiple of the identity (off-diagonal entries 0, equal diagonal);
* an agent K with its own cost: ∂H_K/∂x_k = ∂H_K/∂t = 0 and H_K − H(1) = 0.

Soundness: a symbolic-i check that does not reduce to 0 concludes nothing (it may need a
bound on i, e.g. H(i) = |i − 1/2|·I); the caller then falls back to the per-agent check
(every agent expanded), never to "proved".  The evidence says which was used.
"""

from __future__ import annotations

import sympy as sp

from symbolic.derive import AGENT_INDEX, Symbols, agent_terms, cost_expr

from symbolic import guard

from .bounded import keep
from .canon import is_equal
from .claims import PROVED, CheckResult

_HESS: dict = {}


def cost_classes(problem) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(agents sharing one cost expression, agents with another cost), 1-based.  The
    shared class is the most common cost (ties: the lowest agent) — the spec's ``cost``
    unless most agents override it; any choice is sound, it only decides what is
    expanded."""
    groups: dict = {}
    for k, c in enumerate(problem.costs, start=1):
        groups.setdefault(c, []).append(k)
    best = max(groups.values(), key=lambda ks: (len(ks), -ks[0]))
    shared = tuple(best)
    own = tuple(k for k in range(1, len(problem.costs) + 1) if k not in best)
    return shared, own


def index_hessian(derivation) -> sp.ImmutableMatrix | None:
    """H(i) of the shared cost with i symbolic (in the derivation's symbols), or None if
    no agent shares it."""
    key = id(derivation)
    hit = _HESS.get(key)
    if hit is not None and hit[0] is derivation:
        return hit[1]
    problem = derivation.problem
    shared, _ = cost_classes(problem)
    H = None
    if shared:
        sy = Symbols.of(problem)
        f = cost_expr(problem, sy, shared[0], AGENT_INDEX)   # costs[shared[0] - 1], i free
        H = sp.ImmutableMatrix(agent_terms(f, sy, 0, problem.gains.tau).hessian)
        H = H.xreplace(dict(zip(sy.x, derivation.symbols.x)) | {sy.t: derivation.symbols.t})
    _HESS[key] = (derivation, H)
    return H


def _const_conditions(H, sy) -> list:
    out = []
    for s in tuple(sy.x) + (sy.t,):
        out += list(sp.diff(H, s))
    return out


def _zero(exprs) -> bool:
    return all(is_equal(guard.expand(e, fallback=keep(e)), sp.S.Zero) for e in exprs)


def equal_constant_hessians(derivation) -> tuple[bool, str]:
    """Every agent's Hessian is the same constant multiple of I, shown with a symbolic i
    for the shared cost (``(True, how)``), or not shown this way (``(False, why)``: the
    caller checks agent by agent)."""
    problem = derivation.problem
    sy = derivation.symbols
    shared, own = cost_classes(problem)
    H = index_hessian(derivation)
    if H is None:
        return False, "no agent shares the spec's cost"
    if not _zero(_const_conditions(H, sy)):
        return False, "H(i) of the shared cost was not shown constant in x, t with i symbolic"
    H1 = H.xreplace({AGENT_INDEX: sp.Integer(shared[0])})
    if H.has(AGENT_INDEX) and not _zero(list(H - H1)):
        return False, "H(i) − H(1) does not reduce to 0 with i symbolic"
    m = H1.shape[0]
    if not _zero([H1[r, c] for r in range(m) for c in range(m) if r != c]
                 + [H1[k, k] - H1[0, 0] for k in range(m)]):
        return False, "H(1) is not a multiple of the identity"
    if not (H1[0, 0].is_positive):
        return False, f"σ = {H1[0, 0]} is not shown positive"
    for k in own:
        Hk = sp.ImmutableMatrix(derivation.agent(k).hessian)
        if not _zero(_const_conditions(Hk, sy) + list(Hk - H1)):
            return False, f"agent {k} (own cost): H_{k} is not H(1) = {H1[0, 0]}·I"
    how = (f"agents {_ranges(shared)} share the spec's cost: checked once with a symbolic "
           f"agent index i (integer, 1 ≤ i ≤ {problem.N}): H(i) is constant in x and t and "
           f"H(i) − H(1) reduces to 0 for every i; H(1) = {H1[0, 0]}·I")
    if own:
        how += f"; agents {_ranges(own)} (own cost) expanded one by one: H_K = H(1)"
    return True, how


def premise_by_index(derivation) -> tuple[CheckResult | None, str]:
    """The premise ∇f_i = σx_i + g_i(t) with one σ > 0 (H_i = σI for every agent) and
    so H_i = H_j, with a symbolic i for the shared cost: (result, "") or (None, why)
    when the symbolic-i check does not conclude (the caller checks agent by agent)."""
    ok, how = equal_constant_hessians(derivation)
    if not ok:
        return None, how
    p = derivation.problem
    return CheckResult(PROVED, f"{how} (symbolic i; exact)",
                       scope=f"the spec: all {p.N} agents (symbolic i), m={p.m}"), ""


def _ranges(ks) -> str:
    ks = sorted(ks)
    out, start, prev = [], None, None
    for k in ks + [None]:
        if start is None:
            start = prev = k
        elif k is not None and k == prev + 1:
            prev = k
        else:
            out.append(f"{start}" if start == prev else f"{start}..{prev}")
            start = prev = k
    return ", ".join(out)
