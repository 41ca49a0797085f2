"""The peer of tvswarm's generation (issue 15 goal 3): a plain CasADi script that computes
the same φ_i as tvswarm for the dense bench costs (:func:`bench.specs.dense`) and writes C
with ``ca.CodeGenerator``.  No tvswarm import: what a user would write by hand.

Cost (agent index i an input of the function, as tvswarm shares one derivation):

    f(x, t, i) = x^T Q x + sum_k x_k sin((k+1) t + i)  [+ sum_k log(1 + exp(x_k)) + x_0^4]

It generates φ_i and the other per-agent kernels of a tvswarm artifact (∇f, H, and S_i
for the double integrator) into one C file.  φ_i, with H = ∇²f, g = ∇f, g_t = ∂∇f/∂t:

* single integrator (after Eq. usingleswarm): φ = −H⁻¹(τ g + g_t);
* double integrator (after Eq. uswarm): φ = −H⁻¹(∂/∂t(d∇f/dt) + d∇f/dt) − H g
  + H⁻¹ (dH/dt) H⁻¹ (g_t + g), d∇f/dt = H v + g_t, dH/dt = ∂H/∂t + Σ_k ∂H/∂x_k v_k.

    python -m bench.casadi_plain 24 [--single] [--nonquadratic] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

from bench.specs import dense_matrix


def cost(m: int, nonquadratic: bool, seed: int = 1):
    """(f, x, t, i): the SX cost of :func:`bench.specs.dense`."""
    x = ca.SX.sym("x", m)
    t = ca.SX.sym("t")
    i = ca.SX.sym("i")
    Q = ca.DM(dense_matrix(m, seed).astype(float))
    f = ca.mtimes([x.T, Q, x])
    for k in range(m):
        f += x[k] * ca.sin((k + 1) * t + i)
    if nonquadratic:
        for k in range(m):
            f += ca.log(1 + ca.exp(x[k]))
        f += x[0] ** 4
    return f, x, t, i


def kernels(m: int, dynamics: str = "double", nonquadratic: bool = False,
            tau: float = 1.0) -> dict[str, ca.Function]:
    """{name: Function of (x, v, t, i)}: phi of the single or double integrator, as
    CasADi derives it, and the other per-agent kernels of a tvswarm artifact (grad,
    hessian; S for the double integrator), so both sides generate the same set."""
    f, x, t, i = cost(m, nonquadratic)
    v = ca.SX.sym("v", m)
    H, g = ca.hessian(f, x)
    gt = ca.jacobian(g, t)
    out = {"grad": g, "hessian": H}
    if dynamics == "single":
        out["phi"] = -ca.solve(H, tau * g + gt)
    else:
        dgrad = ca.mtimes(H, v) + gt
        gtt = ca.jacobian(dgrad, t)
        xt = ca.vertcat(x, t)
        Hdot = ca.reshape(ca.jtimes(ca.vec(H), xt, ca.vertcat(v, 1)), m, m)
        S = ca.solve(H, gt + g)
        out["S"] = S
        out["phi"] = (-ca.solve(H, gtt + dgrad) - ca.mtimes(H, g)
                      + ca.solve(H, ca.mtimes(Hdot, S)))
    return {name: ca.Function(f"plain_{name}", [x, v, t, i], [e], ["x", "v", "t", "i"], [name])
            for name, e in out.items()}


def phi_function(m: int, dynamics: str = "double", nonquadratic: bool = False) -> ca.Function:
    """phi(x, v, t, i) of :func:`kernels`."""
    return kernels(m, dynamics, nonquadratic)["phi"]


def generate(m: int, out_dir: Path, dynamics: str = "double",
             nonquadratic: bool = False) -> Path:
    """Derive the kernels with CasADi and write plain_phi.c into ``out_dir``; the path."""
    cg = ca.CodeGenerator("plain_phi.c", {"with_header": False, "verbose": False})
    for fn in kernels(m, dynamics, nonquadratic).values():
        cg.add(fn)
    out_dir.mkdir(parents=True, exist_ok=True)
    return Path(cg.generate(str(out_dir) + "/"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("m", type=int)
    ap.add_argument("--single", action="store_true", help="single integrator")
    ap.add_argument("--nonquadratic", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out or tmp)
        t0 = time.perf_counter()
        path = generate(args.m, out, "single" if args.single else "double", args.nonquadratic)
        print(f"{path.name}: {path.stat().st_size} bytes in {time.perf_counter() - t0:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
