"""Spec texts used by the benchmarks (paper examples plus synthetic costs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


ROOT = Path(__file__).resolve().parents[1]


def paper(name: str) -> str:
    return (ROOT / "examples" / f"{name}.toml").read_text()


def dense_matrix(m: int, seed: int = 1) -> np.ndarray:
    """Q of :func:`dense` (integer, symmetric positive definite): f = x^T Q x + ...,
    so H_i = 2 Q for the quadratic case."""
    rng = np.random.default_rng(seed)
    A = rng.integers(-3, 4, (m, m))
    return A @ A.T + m * np.eye(m, dtype=int)


def dense(m: int, *, dynamics: str = "double", nonquadratic: bool = False, agents: int = 3,
          seed: int = 1) -> str:
    """A dense quadratic cost x^T Q x + sum_k x_k sin((k+1) t + i) in m dimensions,
    optionally plus non-quadratic terms log(1 + exp(x_k)) and x_0^4."""
    names = [f"x{k}" for k in range(m)]
    Q = dense_matrix(m, seed)
    terms = []
    for a in range(m):
        for b in range(a, m):
            c = int(Q[a, b]) * (1 if a == b else 2)
            if c:
                terms.append(f"{c}*{names[a]}*{names[b]}")
    terms += [f"{names[k]}*sin({k + 1}*t + i)" for k in range(m)]
    if nonquadratic:
        terms += [f"log(1 + exp({names[k]}))" for k in range(m)] + [f"{names[0]}**4"]
    gains = {"alpha": 1.0, "beta": 1.0}
    if dynamics == "single":
        gains["tau"] = 1.0
    kind = "nq" if nonquadratic else "dense"
    data = {"name": f"{kind}{m}", "dynamics": dynamics, "agents": agents, "state": names,
            "cost": " + ".join(terms), "gains": gains, "swarm": {"radius": 5.0, "spacing": 0.5}}
    from symbolic.spec import dump_spec, problem_from_dict   # SymPy: not for casadi_plain
    return dump_spec(problem_from_dict(data))


#: g(u) of :func:`smooth`, the per-coordinate non-quadratic term
SMOOTH = {"log-cosh": "log(cosh({u}))", "softplus": "log(1 + exp({u}))"}


def smooth(kind: str, m: int = 3, *, dynamics: str = "single", agents: int = 3) -> str:
    """A separable non-quadratic cost sum_k g(x_k - sin((k+1) t + i)) + x_k**2/4 with g
    of :data:`SMOOTH` (log-cosh or softplus): H_i diagonal, g'' > 0, so H_i > 0."""
    names = [f"x{k}" for k in range(m)]
    g = SMOOTH[kind]
    terms = [g.format(u=f"{x} - sin({k + 1}*t + i)") + f" + {x}**2/4" for k, x in enumerate(names)]
    gains = {"alpha": 1.0, "beta": 1.0}
    if dynamics == "single":
        gains["tau"] = 1.0
    data = {"name": kind.replace("-", "") + str(m), "dynamics": dynamics, "agents": agents,
            "state": names, "cost": " + ".join(terms), "gains": gains,
            "swarm": {"radius": 5.0, "spacing": 0.5}}
    from symbolic.spec import dump_spec, problem_from_dict   # SymPy: not for casadi_plain
    return dump_spec(problem_from_dict(data))
