"""One memoised bottom-up rewrite of a SymPy expression DAG, the base of the body
builder's passes (:mod:`codegen.sympy.body`) and of the rewrite rules
(:mod:`codegen.sympy.rewrite`)."""

from __future__ import annotations

import sympy as sp


class NodeMap:
    """``self(e)``: the image of ``e`` with every node replaced, children first, by
    :meth:`leaf` (a node without arguments) or :meth:`node` (given its children's
    images).  Iterative, since expressions can be deeper than Python's recursion limit,
    and memoised in ``self.memo``, so a node shared in the DAG is mapped once."""

    def __init__(self) -> None:
        self.memo: dict[sp.Basic, sp.Basic] = {}

    def __call__(self, e: sp.Basic) -> sp.Basic:
        memo = self.memo
        stack = [(e, False)]
        while stack:
            n, done = stack.pop()
            if n in memo:
                continue
            if not done:
                stack.append((n, True))
                stack.extend((a, False) for a in n.args if a not in memo)
                continue
            memo[n] = self.node(n, tuple(memo[a] for a in n.args)) if n.args else self.leaf(n)
        return memo[e]

    def leaf(self, e: sp.Basic) -> sp.Basic:
        return e

    def node(self, e: sp.Basic, args: tuple) -> sp.Basic:
        """Default: ``e`` rebuilt from the mapped ``args`` (``e`` itself if unchanged)."""
        return e if args == e.args else e.func(*args)
