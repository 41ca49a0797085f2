"""Controller benchmark: ns per NAME_phi / NAME_control call.

Compares, side by side in one run: the sympy C backend, the casadi C backend (both
called from a C driver loop, -O2), sympy.lambdify + NumPy of the same phi program and
a CasADi Function called from Python.  Also prints generated code size and compile
time per backend.  Ratios, not absolute times, are the result.

    python -m bench.controller [--quick]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import specs
from codegen.emit import generate
from symbolic.casadi_terms import casadi_functions
from symbolic.derive import derive
from symbolic.spec import parse_spec

HERE = Path(__file__).resolve().parent
CFLAGS = ["-std=c99", "-O2", "-pedantic", "-Wall", "-Wextra", "-Werror"]


def c_timing(der, backend: str, work: Path, iters: int) -> dict:
    name = der.problem.name
    gen = work / backend
    generate(der, gen, backend=backend)
    exe = gen / "bench"
    start = time.perf_counter()
    subprocess.run(["cc", *CFLAGS, f"-DNAME={name}", f'-DHEADER="{name}.h"', f"-I{gen}",
                    str(HERE / "driver.c"), str(gen / f"{name}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    compile_s = time.perf_counter() - start
    out = subprocess.run([str(exe), str(iters)], check=True, capture_output=True, text=True).stdout
    phi_ns, control_ns, _ = out.split()
    size = sum(p.stat().st_size for p in gen.glob("*.[ch]"))
    return {"phi_ns": float(phi_ns), "control_ns": float(control_ns), "compile_s": compile_s,
            "code_bytes": size}


def python_timing(der, calls: int) -> dict:
    p = der.problem
    sy = der.symbols
    prog = der.agent(1).phi(p.dynamics)
    f = prog.lambdify((*sy.x, *sy.v, sy.t))
    x = [0.1 * (k + 1) for k in range(p.m)]
    v = [0.0] * p.m
    start = time.perf_counter()
    for k in range(calls):
        f(*x, *v, 1e-6 * k)
    lam = (time.perf_counter() - start) / calls * 1e9
    cf = casadi_functions(p, 1)["phi_" + p.dynamics]
    start = time.perf_counter()
    for k in range(calls):
        cf(1e-6 * k, x, v)
    cas = (time.perf_counter() - start) / calls * 1e9
    return {"lambdify_ns": lam, "casadi_py_ns": cas}


def run(quick: bool = False) -> list[dict]:
    cases = [("paper_single", specs.paper("paper_single")), ("paper_double", specs.paper("paper_double")),
             ("dense m=6", specs.dense(6)), ("dense m=24", specs.dense(24))]
    iters = 20000 if quick else 200000
    calls = 300 if quick else 2000
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, text in cases:
            print(f"  controller: {label} ...", file=sys.stderr, flush=True)
            der = derive(parse_spec(text))
            work = Path(tmp) / der.problem.name
            row = {"case": label, "m": der.problem.m}
            for backend in ("sympy", "casadi"):
                for k, v in c_timing(der, backend, work, iters).items():
                    row[f"{backend}_{k}"] = v
            row.update(python_timing(der, calls))
            rows.append(row)
    return rows


def table(rows: list[dict]) -> str:
    head = ("case", "sympy C phi ns", "casadi C phi ns", "casadi/sympy", "lambdify/sympy",
            "casadi-py/sympy", "sympy control ns", "casadi control ns",
            "sympy .c bytes", "casadi .c bytes", "sympy cc s", "casadi cc s")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        s = r["sympy_phi_ns"]
        lines.append("| " + " | ".join([
            r["case"], f"{s:.1f}", f"{r['casadi_phi_ns']:.1f}", f"{r['casadi_phi_ns'] / s:.2f}x",
            f"{r['lambdify_ns'] / s:.0f}x", f"{r['casadi_py_ns'] / s:.0f}x",
            f"{r['sympy_control_ns']:.1f}", f"{r['casadi_control_ns']:.1f}",
            str(r["sympy_code_bytes"]), str(r["casadi_code_bytes"]),
            f"{r['sympy_compile_s']:.2f}", f"{r['casadi_compile_s']:.2f}"]) + " |")
    return "\n".join(lines)


def verdicts(rows: list[dict]) -> list[str]:
    out = []
    for r in rows:
        s = r["sympy_phi_ns"]
        if r["casadi_phi_ns"] < s:
            out.append(f"MISSED ({r['case']}): sympy backend slower than casadi "
                       f"({s:.1f} vs {r['casadi_phi_ns']:.1f} ns)")
        if r["lambdify_ns"] / s < 100:
            out.append(f"MISSED ({r['case']}): sympy backend only {r['lambdify_ns'] / s:.0f}x "
                       f"faster than lambdify (aim 100x)")
        if r["m"] == 24 and r["sympy_compile_s"] > 5:
            out.append(f"MISSED ({r['case']}): m=24 compiles in {r['sympy_compile_s']:.1f} s (> 5 s)")
    return out or ["all controller aims met (sympy >= casadi speed, >= 100x lambdify, m=24 compiles < 5 s)"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer iterations")
    args = ap.parse_args(argv)
    rows = run(args.quick)
    print(table(rows))
    print("\n".join(verdicts(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
