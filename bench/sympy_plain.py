"""A floor for the SymPy side of generation (issue 15 goal 3): a plain SymPy script that
derives the same kernels as :mod:`bench.casadi_plain` (∇f, H, φ_i and, for the double
integrator, S_i of the dense bench cost, agent index i a symbol) and prints them as C
with SymPy's own ``cse`` and ``ccode``.  No tvswarm import: what a careful SymPy user
writes by hand, so its time is what SymPy itself needs for this work, a peer for
tvswarm's sympy backend as the plain CasADi script is for the casadi backend.

"Careful": the linear solves are Gaussian elimination with every pivot row's entries
bound to fresh symbols (as a straight-line program), since ``Matrix.LUsolve`` on a
symbolic Hessian swells exponentially; for a numeric (constant) Hessian the elimination
runs on numbers and the right-hand sides stay linear forms.

* single integrator (after Eq. usingleswarm): φ = −H⁻¹(τ g + g_t);
* double integrator (after Eq. uswarm): φ = −H⁻¹(∂/∂t(d∇f/dt) + d∇f/dt) − H g
  + H⁻¹ (dH/dt) H⁻¹ (g_t + g), S = H⁻¹(g_t + g).

    python -m bench.sympy_plain 6 [--single] [--nonquadratic]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import sympy as sp

from bench.specs import dense_matrix


def symbols(m: int):
    """(x, v, t, i): the kernels' inputs, named as their C (``x[k]``, ``v[k]``)."""
    return (tuple(sp.Symbol(f"x[{k}]", real=True) for k in range(m)),
            tuple(sp.Symbol(f"v[{k}]", real=True) for k in range(m)),
            *sp.symbols("t i", real=True))


def cost(m: int, nonquadratic: bool, seed: int = 1):
    """(f, x, t, i): the SymPy cost of :func:`bench.specs.dense`."""
    x, _, t, i = symbols(m)
    Q = dense_matrix(m, seed)
    f = sp.Add(*[int(Q[a, b]) * x[a] * x[b] for a in range(m) for b in range(m)])
    f += sp.Add(*[x[k] * sp.sin((k + 1) * t + i) for k in range(m)])
    if nonquadratic:
        f += sp.Add(*[sp.log(1 + sp.exp(x[k])) for k in range(m)]) + x[0] ** 4
    return f, sp.Matrix(x), t, i


class _Solver:
    """H⁻¹ b by Gaussian elimination (no pivoting: H is positive definite), every
    eliminated entry bound to a symbol; the bindings are returned with the outputs."""

    def __init__(self, H: sp.Matrix, steps: list):
        self.m = H.rows
        self.steps = steps
        self.numeric = all(e.is_Number for e in H)
        A = H.copy()
        self.L = sp.zeros(self.m, self.m)
        for k in range(self.m):
            for r in range(k + 1, self.m):
                lk = self._bind(A[r, k] / A[k, k])
                self.L[r, k] = lk
                for c in range(k + 1, self.m):
                    A[r, c] = self._bind(A[r, c] - lk * A[k, c])
        self.U = A

    def _bind(self, e):
        if self.numeric or e.is_Number or e.is_Symbol:
            return e
        s = sp.Symbol(f"w{len(self.steps)}")
        self.steps.append((s, e))
        return s

    def __call__(self, b: sp.Matrix) -> sp.Matrix:
        y = list(b)
        for r in range(self.m):
            y[r] = self._bind(y[r] - sp.Add(*[self.L[r, c] * y[c] for c in range(r)]))
        for r in reversed(range(self.m)):
            y[r] = self._bind((y[r] - sp.Add(*[self.U[r, c] * y[c]
                                               for c in range(r + 1, self.m)])) / self.U[r, r])
        return sp.Matrix(y)


def kernels(m: int, dynamics: str = "double", nonquadratic: bool = False,
            tau: float = 1.0) -> dict[str, tuple[list, list]]:
    """{name: (steps, outputs)} of the kernels of :mod:`bench.casadi_plain`."""
    f, x, t, i = cost(m, nonquadratic)
    v = sp.Matrix(symbols(m)[1])
    g = sp.Matrix([f.diff(xk) for xk in x])
    H = sp.Matrix(m, m, lambda r, c: g[r].diff(x[c]))
    gt = g.diff(t)
    out: dict[str, tuple[list, list]] = {"grad": ([], list(g)), "hessian": ([], list(H))}
    steps: list = []
    solve = _Solver(H, steps)
    if dynamics == "single":
        out["phi"] = (steps, list(-solve(sp.nsimplify(tau) * g + gt)))
    else:
        dgrad = H * v + gt
        gtt = dgrad.diff(t)
        Hdot = H.diff(t) + sp.Matrix(m, m, lambda r, c: sum(H[r, c].diff(x[k]) * v[k]
                                                           for k in range(m)))
        S = solve(gt + g)
        out["S"] = (list(steps), list(S))
        out["phi"] = (steps, list(-solve(gtt + dgrad) - H * g + solve(Hdot * S)))
    return out


def _live(steps: list, outs: list) -> list:
    """The steps the outputs depend on (the others dropped), in order."""
    need = set().union(*(e.free_symbols for e in outs))
    keep = []
    for s, e in reversed(steps):
        if s in need:
            keep.append((s, e))
            need |= e.free_symbols
    return keep[::-1]


def _ordered(reps: list, steps: list) -> list:
    """CSE temporaries and program steps in one order where every name is defined
    before it is read (each list is already in order within itself)."""
    index = {s: k for k, (s, _) in enumerate(steps)}     # step -> its position
    level: dict = {}                                     # temporary -> last step it reads
    after: dict[int, list] = {}
    for r, e in reps:
        lv = max((index[s] if s in index else level[s]
                  for s in e.free_symbols if s in index or s in level), default=-1)
        level[r] = lv
        after.setdefault(lv, []).append((r, e))
    out = list(after.get(-1, []))
    for k, step in enumerate(steps):
        out.append(step)
        out += after.get(k, [])
    return out


def generate(m: int, out_dir: Path, dynamics: str = "double",
             nonquadratic: bool = False) -> Path:
    """Derive the kernels with SymPy and write plain_sympy.c (one function per kernel,
    one ``cse`` each, ``ccode`` for every line) into ``out_dir``; the path."""
    chunks = ["#include <math.h>"]
    for name, (steps, outs) in kernels(m, dynamics, nonquadratic).items():
        steps = _live(steps, outs)
        reps, reduced = sp.cse([e for _, e in steps] + list(outs),
                               symbols=sp.numbered_symbols("c"))
        lines = [f"void plain_{name}(const double *x, const double *v, double t, double i, "
                 f"double *out) {{", "  (void)x; (void)v; (void)t; (void)i;"]
        for s, e in _ordered(reps, [(s, e) for (s, _), e in zip(steps, reduced)]):
            lines.append(f"  const double {s} = {sp.ccode(e)};")
        for k, e in enumerate(reduced[len(steps):]):
            lines.append(f"  out[{k}] = {sp.ccode(e)};")
        lines.append("}")
        chunks.append("\n".join(lines))
    text = "\n\n".join(chunks) + "\n"
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "plain_sympy.c"
    path.write_text(text)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("m", type=int)
    ap.add_argument("--single", action="store_true", help="single integrator")
    ap.add_argument("--nonquadratic", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = generate(args.m, Path(tmp), "single" if args.single else "double",
                        args.nonquadratic)
        print(f"{path.name}: {path.stat().st_size} bytes in {time.perf_counter() - t0:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
