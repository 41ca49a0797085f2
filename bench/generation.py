"""Generation benchmark (issue 15 goal 3): derive + generate of tvswarm vs a plain CasADi
script (bench/casadi_plain.py) on the same φ_i, measured side by side in one process.

For the dense bench costs (bench.specs.dense, 3 agents; quadratic and non-quadratic) at
m = 6, 12, 24 and both dynamics (single integrator, Eq. usingleswarm; double, Eq. uswarm):

* plain: ``bench.casadi_plain.generate`` (CasADi AD of φ, ``ca.CodeGenerator`` of it);
* sympy: ``parse_spec`` + ``symbolic.derive`` + ``codegen.emit.generate(backend="sympy")``
  (the whole artifact: every kernel and the control layer);
* casadi: ``parse_spec`` + ``codegen.emit.generate(problem, backend="casadi")`` (no SymPy
  derivation).

SymPy's cache is cleared before each tvswarm side, so each starts cold.  The aim is
sympy / plain <= 3x (and casadi / plain) for m = 6 .. 24.  No compilation here
(bench.pipeline times the compiler).

    python -m bench.generation [--quick] [--write]

``--write``: replace the section "## Generation (issue 15 goal 3)" of bench/results.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

from sympy.core.cache import clear_cache

from bench import casadi_plain, specs
from codegen.emit import generate
from symbolic.derive import derive
from symbolic.spec import parse_spec

MS = (6, 12, 24)
MS_QUICK = (6,)
CASES = (("quadratic", False), ("non-quadratic", True))
DYNAMICS = ("single", "double")
AIM = 3.0
SECTION = "## Generation (issue 15 goal 3)"


def measure(m: int, dynamics: str, nonquadratic: bool, work: Path) -> dict:
    text = specs.dense(m, dynamics=dynamics, nonquadratic=nonquadratic)
    tag = f"{dynamics}_{'nq' if nonquadratic else 'q'}{m}"
    t0 = time.perf_counter()
    casadi_plain.generate(m, work / f"plain_{tag}", dynamics, nonquadratic)
    plain = time.perf_counter() - t0
    clear_cache()
    t0 = time.perf_counter()
    problem = parse_spec(text)
    der = derive(problem)
    t1 = time.perf_counter()
    generate(der, work / f"sympy_{tag}", backend="sympy")
    t2 = time.perf_counter()
    clear_cache()
    t3 = time.perf_counter()
    generate(parse_spec(text), work / f"casadi_{tag}", backend="casadi")
    t4 = time.perf_counter()
    return {"m": m, "dynamics": dynamics, "plain_s": plain, "derive_s": t1 - t0,
            "generate_s": t2 - t1, "sympy_s": t2 - t0, "casadi_s": t4 - t3}


def run(quick: bool = False) -> dict:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, nq in CASES:
            for dyn in DYNAMICS:
                for m in MS_QUICK if quick else MS:
                    print(f"  generation: {label} {dyn} m = {m} ...", file=sys.stderr,
                          flush=True)
                    rows.append({"cost": label, **measure(m, dyn, nq, Path(tmp))})
    return {"rows": rows}


def table(res: dict) -> str:
    lines = ["| cost | dynamics | m | plain CasADi s | sympy: derive s | generate s | total s | "
             "sympy / plain | casadi backend s | casadi / plain |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['cost']} | {r['dynamics']} | {r['m']} | {r['plain_s']:.3f} | "
                     f"{r['derive_s']:.3f} | {r['generate_s']:.3f} | {r['sympy_s']:.3f} | "
                     f"{r['sympy_s'] / r['plain_s']:.1f}x | {r['casadi_s']:.3f} | "
                     f"{r['casadi_s'] / r['plain_s']:.1f}x |")
    return "\n".join(lines)


def verdicts(res: dict) -> list[str]:
    out = []
    for r in res["rows"]:
        for side in ("sympy", "casadi"):
            ratio = r[f"{side}_s"] / r["plain_s"]
            if ratio > AIM:
                out.append(f"MISSED (generation, {r['cost']} {r['dynamics']} m={r['m']}): "
                           f"{side} derive+generate {ratio:.1f}x the plain CasADi script "
                           f"(> {AIM:g}x)")
    return out or [f"generation aims met (<= {AIM:g}x the plain CasADi script)"]


def rows(res: dict) -> list[tuple]:
    """Rows for bench.run_all's one table."""
    out = []
    for r in res["rows"]:
        for side in ("sympy", "casadi"):
            ratio = r[f"{side}_s"] / r["plain_s"]
            out.append(("generation", f"{r['cost']} {r['dynamics']} m={r['m']}: {side} "
                        f"derive+generate / plain CasADi script ({r[f'{side}_s']:.2f} s / "
                        f"{r['plain_s']:.2f} s)", f"{ratio:.1f}x", f"<= {AIM:g}x", ratio <= AIM))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="m = 6 only")
    ap.add_argument("--write", action="store_true",
                    help=f"replace the '{SECTION}' section of bench/results.md")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    start = time.perf_counter()
    res = run(args.quick)
    wall = time.perf_counter() - start
    load1 = os.getloadavg()
    md = "\n".join([
        SECTION, "",
        f"`python -m bench.generation{' --quick' if args.quick else ''} --write` on "
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {wall:.0f} s; load average (1 min) "
        f"before / after: {load0[0]:.2f} / {load1[0]:.2f} (shared machine; each row's sides "
        "ran one after the other in the same process).  plain = bench/casadi_plain.py "
        "(∇f, H, φ and S of one agent, i an input); sympy = parse + derive + the whole "
        "artifact; casadi = the casadi backend from the Problem.", "",
        table(res), "", *[f"- {v}" for v in verdicts(res)], ""])
    print(md)
    if args.write:
        from bench.run_all import RESULTS, _replace_section
        old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
        RESULTS.write_text(_replace_section(old, SECTION, md))
        print(f"wrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
