"""Spec texts used by the benchmarks (paper examples plus synthetic costs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def paper(name: str) -> str:
    return (ROOT / "examples" / f"{name}.toml").read_text()


def dense(m: int, *, dynamics: str = "double", nonquadratic: bool = False, agents: int = 3,
          seed: int = 1) -> str:
    """A dense quadratic cost x^T Q x + sum_k x_k sin((k+1) t + i) in m dimensions,
    optionally plus non-quadratic terms log(1 + exp(x_k)) and x_0^4."""
    rng = np.random.default_rng(seed)
    names = [f"x{k}" for k in range(m)]
    A = rng.integers(-3, 4, (m, m))
    Q = A @ A.T + m * np.eye(m, dtype=int)
    terms = []
    for a in range(m):
        for b in range(a, m):
            c = int(Q[a, b]) * (1 if a == b else 2)
            if c:
                terms.append(f"{c}*{names[a]}*{names[b]}")
    terms += [f"{names[k]}*sin({k + 1}*t + i)" for k in range(m)]
    if nonquadratic:
        terms += [f"log(1 + exp({names[k]}))" for k in range(m)] + [f"{names[0]}**4"]
    state = ", ".join(f'"{n}"' for n in names)
    tau = "tau = 1.0\n" if dynamics == "single" else ""
    kind = "nq" if nonquadratic else "dense"
    return (f'name = "{kind}{m}"\ndynamics = "{dynamics}"\nagents = {agents}\n'
            f'state = [{state}]\ncost = "{" + ".join(terms)}"\n'
            f"[gains]\nalpha = 1.0\nbeta = 1.0\n{tau}[swarm]\nradius = 5.0\nspacing = 0.5\n")
