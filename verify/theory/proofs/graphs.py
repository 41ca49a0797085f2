"""Graphs the compact-form identities are checked on: :class:`Graph` (oriented incidence
matrix D, Laplacian L = DDᵀ), K_N, P_N, S_N and every connected graph on N nodes.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Iterable

import sympy as sp


@dataclass(frozen=True)
class Graph:
    """Undirected unweighted graph on N nodes (0-based edges i < j), oriented
    incidence matrix D (N × |E|, +1 at i, −1 at j) and Laplacian L."""

    N: int
    edges: tuple[tuple[int, int], ...]
    name: str = ""

    def neighbours(self, i: int) -> tuple[int, ...]:
        return tuple(sorted({b for a, b in self.edges if a == i} | {a for a, b in self.edges if b == i}))

    @property
    def D(self) -> sp.ImmutableMatrix:
        M = sp.zeros(self.N, len(self.edges))
        for e, (a, b) in enumerate(self.edges):
            M[a, e], M[b, e] = 1, -1
        return sp.ImmutableMatrix(M)

    @property
    def L(self) -> sp.ImmutableMatrix:
        M = sp.zeros(self.N, self.N)
        for a, b in self.edges:
            M[a, a] += 1
            M[b, b] += 1
            M[a, b] -= 1
            M[b, a] -= 1
        return sp.ImmutableMatrix(M)

    def connected(self) -> bool:
        seen, todo = {0}, [0]
        while todo:
            a = todo.pop()
            for b in self.neighbours(a):
                if b not in seen:
                    seen.add(b)
                    todo.append(b)
        return len(seen) == self.N

    def label(self) -> str:
        return self.name or "{" + ", ".join(f"({a + 1},{b + 1})" for a, b in self.edges) + "}"


def complete_graph(N: int) -> Graph:
    return Graph(N, tuple(itertools.combinations(range(N), 2)), f"K{N}")


def path_graph(N: int) -> Graph:
    return Graph(N, tuple((i, i + 1) for i in range(N - 1)), f"P{N}")


def star_graph(N: int) -> Graph:
    return Graph(N, tuple((0, i) for i in range(1, N)), f"S{N}")


def test_graphs(N: int) -> tuple[Graph, ...]:
    """The graphs the compact-form identities are checked on."""
    out = [complete_graph(N)]
    if N >= 3:
        out.append(path_graph(N))
    if N >= 4:
        out.append(star_graph(N))
    return tuple(out)


def all_connected_graphs(N: int) -> Iterable[Graph]:
    pairs = list(itertools.combinations(range(N), 2))
    for mask in range(1, 2 ** len(pairs)):
        g = Graph(N, tuple(p for b, p in enumerate(pairs) if mask >> b & 1))
        if g.connected():
            yield g
