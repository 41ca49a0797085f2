"""Controller benchmark: ns per NAME_phi / NAME_control call.

Compares, side by side in one run: the sympy C backend, the casadi C backend (both
called from a C driver loop, -O2), sympy.lambdify + NumPy of the same phi program and
a CasADi Function called from Python; and, per backend, the run-time-parameter form
(``NAME_params``, the default) against the compiled-in form (``--constants compiled``;
aim: run-time <= 1.15x compiled-in).  Also prints generated code size and compile time
per backend.  Ratios, not absolute times, are the result.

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


#: the run-time and compiled-in drivers run alternately this many times; the minimum
#: ns/call of each is kept (a shared machine's load hits both alike)
REPEATS = 5


def c_build(der, backend: str, work: Path, constants: str = "runtime") -> tuple[Path, dict]:
    """Generate and compile the driver; (executable, code size and compile time)."""
    name = der.problem.name
    gen = work / f"{backend}-{constants}"
    generate(der, gen, backend=backend, constants=constants)
    exe = gen / "bench"
    start = time.perf_counter()
    rt = ["-DRUNTIME"] if constants == "runtime" else []
    subprocess.run(["cc", *CFLAGS, *rt, f"-DNAME={name}", f"-DUNAME={name.upper()}",
                    f'-DHEADER="{name}.h"', f"-I{gen}",
                    str(HERE / "driver.c"), str(gen / f"{name}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    compile_s = time.perf_counter() - start
    size = sum(p.stat().st_size for p in gen.glob("*.[ch]"))
    return exe, {"compile_s": compile_s, "code_bytes": size}


def c_run(exe: Path, iters: int) -> tuple[float, float]:
    out = subprocess.run([str(exe), str(iters)], check=True, capture_output=True, text=True).stdout
    phi_ns, control_ns, _ = out.split()
    return float(phi_ns), float(control_ns)


def c_timings(der, backend: str, work: Path, iters: int) -> dict:
    """ns per NAME_phi / NAME_control call of the run-time form and of the compiled-in
    form (keys ``phi_ns``... and ``compiled_phi_ns``...), measured alternately."""
    exes, row = {}, {}
    for constants, pre in (("runtime", ""), ("compiled", "compiled_")):
        exes[pre], info = c_build(der, backend, work, constants)
        row.update({pre + k: v for k, v in info.items()})
        row[pre + "phi_ns"] = row[pre + "control_ns"] = float("inf")
    for _ in range(REPEATS):
        for pre, exe in exes.items():
            phi, control = c_run(exe, iters)
            row[pre + "phi_ns"] = min(row[pre + "phi_ns"], phi)
            row[pre + "control_ns"] = min(row[pre + "control_ns"], control)
    return row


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
                for k, v in c_timings(der, backend, work, iters).items():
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
    head = ("case", "backend", "run-time phi ns", "compiled-in phi ns", "phi ratio",
            "run-time control ns", "compiled-in control ns", "control ratio")
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        for b in ("sympy", "casadi"):
            lines.append("| " + " | ".join([
                r["case"], b, f"{r[f'{b}_phi_ns']:.1f}", f"{r[f'{b}_compiled_phi_ns']:.1f}",
                f"{r[f'{b}_phi_ns'] / r[f'{b}_compiled_phi_ns']:.2f}x",
                f"{r[f'{b}_control_ns']:.1f}", f"{r[f'{b}_compiled_control_ns']:.1f}",
                f"{r[f'{b}_control_ns'] / r[f'{b}_compiled_control_ns']:.2f}x"]) + " |")
    return "\n".join(lines)


#: aim of the run-time-parameter form: at most this many times the compiled-in ns/call
RUNTIME_AIM = 1.15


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
        for b in ("sympy", "casadi"):
            for what in ("phi", "control"):
                q = r[f"{b}_{what}_ns"] / r[f"{b}_compiled_{what}_ns"]
                if q > RUNTIME_AIM:
                    out.append(f"MISSED ({r['case']}, {b}): run-time parameters cost {q:.2f}x "
                               f"the compiled-in NAME_{what} (aim <= {RUNTIME_AIM}x)")
        if r["m"] == 24 and r["sympy_compile_s"] > 5:
            out.append(f"MISSED ({r['case']}): m=24 compiles in {r['sympy_compile_s']:.1f} s (> 5 s)")
    return out or ["all controller aims met (sympy >= casadi speed, >= 100x lambdify, m=24 "
                   f"compiles < 5 s, run-time parameters <= {RUNTIME_AIM}x compiled-in)"]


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
