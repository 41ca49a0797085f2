"""Generation benchmark (issue 15 goal 3): derive + generate of tvswarm vs a plain CasADi
script (bench/casadi_plain.py) on the same φ_i, measured side by side in one process.

For the dense bench costs (bench.specs.dense, 3 agents; quadratic and non-quadratic) at
m = 6, 12, 24 and both dynamics (single integrator, Eq. usingleswarm; double, Eq. uswarm):

* plain: ``bench.casadi_plain.generate`` (CasADi AD of φ, ``ca.CodeGenerator`` of it);
* sympy: ``parse_spec`` + ``symbolic.derive`` + ``codegen.emit.generate(backend="sympy")``
  (the whole artifact: every kernel and the control layer);
* casadi: ``parse_spec`` + ``codegen.emit.generate(problem, backend="casadi")`` (no SymPy
  derivation);
* plain SymPy: ``bench.sympy_plain.generate`` (the same kernels derived by a careful
  hand-written SymPy script, ``cse`` + ``ccode``): what SymPy itself needs for this work,
  the peer of the sympy backend as the plain CasADi script is of the casadi backend.

SymPy's cache is cleared before each tvswarm side, so each starts cold.  The aim is
sympy / plain <= 3x (and casadi / plain) for m = 6 .. 24.  Both sides are warmed up once
(imports, CasADi's first calls) before the first row; the plain script and the casadi
backend are timed ``REPEATS`` times (up to ``MAX_REPEATS`` for rows of tens of
milliseconds), interleaved, and the fastest of each is kept (the machine is shared: a
run-to-run spread of 2x on tens of milliseconds is common); the SymPy sides (seconds)
are timed once.

Goal 4 (compile): for the m = 24 rows (m = 6 with ``--quick``) the whole generated
``NAME.c`` of each backend is compiled to an object with :func:`codegen.toolchain.compiler`
and :data:`codegen.toolchain.STRICT_CFLAGS`; derive + generate + compile (wall) is compared
with the 5 s aim, and the compiler's CPU time is printed beside its wall time.

    python -m bench.generation [--quick] [--write]

``--write``: replace the section "## Generation (issue 15 goal 3)" of bench/results.md.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

from sympy.core.cache import clear_cache

from bench import casadi_plain, specs, sympy_plain
from codegen.emit import generate
from codegen.toolchain import STRICT_CFLAGS, compiler
from symbolic.derive import derive
from symbolic.spec import parse_spec

MS = (6, 12, 24)
MS_QUICK = (6,)
CASES = (("quadratic", False), ("non-quadratic", True))
DYNAMICS = ("single", "double")
AIM = 3.0
#: goal 4: derive + generate + compile of the m = 24 artifact, seconds
COMPILE_AIM = 5.0
#: timed runs of the plain script and of the casadi backend per row (fastest kept):
#: at least REPEATS, more (up to MAX_REPEATS) while both sides together stay under
#: SHORT_S seconds a run, since a shared machine's spread on tens of ms is large
REPEATS = 3
MAX_REPEATS = 15
SHORT_S = 1.0
SECTION = "## Generation (issue 15 goal 3)"


def compile_seconds(folder: Path, name: str) -> tuple[float, float]:
    """(wall, CPU) seconds of compiling ``folder/NAME.c`` to an object with the strict
    flags; CPU is the compiler processes' user + system time (``RUSAGE_CHILDREN``), which
    the load of a shared machine inflates much less than the wall time."""
    cmd = [*compiler(), *STRICT_CFLAGS, "-c", str(folder / f"{name}.c"),
           "-o", str(folder / f"{name}.o")]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _casadi_side(text: str, out: Path) -> float:
    clear_cache()
    t0 = time.perf_counter()
    generate(parse_spec(text), out, backend="casadi")
    return time.perf_counter() - t0


def _plain_side(m: int, out: Path, dynamics: str, nonquadratic: bool) -> float:
    t0 = time.perf_counter()
    casadi_plain.generate(m, out, dynamics, nonquadratic)
    return time.perf_counter() - t0


def _sympy_plain_side(m: int, out: Path, dynamics: str, nonquadratic: bool) -> float:
    clear_cache()
    t0 = time.perf_counter()
    sympy_plain.generate(m, out, dynamics, nonquadratic)
    return time.perf_counter() - t0


def measure(m: int, dynamics: str, nonquadratic: bool, work: Path,
            with_compile: bool = False) -> dict:
    text = specs.dense(m, dynamics=dynamics, nonquadratic=nonquadratic)
    tag = f"{dynamics}_{'nq' if nonquadratic else 'q'}{m}"
    plain, cas = [], []
    runs = REPEATS
    while len(plain) < runs:
        plain.append(_plain_side(m, work / f"plain_{tag}", dynamics, nonquadratic))
        cas.append(_casadi_side(text, work / f"casadi_{tag}"))
        if len(plain) == 1:     # short sides (tens of ms) are run more often
            runs = max(REPEATS, min(MAX_REPEATS, int(SHORT_S / (plain[0] + cas[0]))))
    clear_cache()
    t0 = time.perf_counter()
    problem = parse_spec(text)
    der = derive(problem)
    t1 = time.perf_counter()
    generate(der, work / f"sympy_{tag}", backend="sympy")
    t2 = time.perf_counter()
    row = {"m": m, "dynamics": dynamics, "plain_s": min(plain), "derive_s": t1 - t0,
           "generate_s": t2 - t1, "sympy_s": t2 - t0, "casadi_s": min(cas),
           "sympy_plain_s": _sympy_plain_side(m, work / f"sympy_plain_{tag}", dynamics,
                                              nonquadratic),
           "plain_runs_s": plain, "casadi_runs_s": cas}
    if with_compile:
        name = problem.name
        row["sympy_cc_s"], row["sympy_cc_cpu_s"] = compile_seconds(work / f"sympy_{tag}", name)
        row["casadi_cc_s"], row["casadi_cc_cpu_s"] = compile_seconds(work / f"casadi_{tag}",
                                                                     name)
        row["casadi_c_bytes"] = (work / f"casadi_{tag}" / f"{name}.c").stat().st_size
        row["sympy_c_bytes"] = (work / f"sympy_{tag}" / f"{name}.c").stat().st_size
    return row


def _warm_up(work: Path) -> None:
    """One small run of each side (imports and CasADi's first calls are not timed)."""
    text = specs.dense(2)
    casadi_plain.generate(2, work / "warm_plain", "double", False)
    sympy_plain.generate(2, work / "warm_sympy_plain", "double", False)
    generate(parse_spec(text), work / "warm_casadi", backend="casadi")
    generate(derive(parse_spec(text)), work / "warm_sympy", backend="sympy")


def run(quick: bool = False) -> dict:
    rows = []
    ms = MS_QUICK if quick else MS
    with tempfile.TemporaryDirectory() as tmp:
        _warm_up(Path(tmp))
        for label, nq in CASES:
            for dyn in DYNAMICS:
                for m in ms:
                    print(f"  generation: {label} {dyn} m = {m} ...", file=sys.stderr,
                          flush=True)
                    rows.append({"cost": label, **measure(m, dyn, nq, Path(tmp),
                                                          with_compile=m == max(ms))})
    return {"rows": rows}


def table(res: dict) -> str:
    lines = ["| cost | dynamics | m | plain CasADi s | sympy: derive s | generate s | total s | "
             "sympy / plain | casadi backend s | casadi / plain | plain SymPy s | "
             "plain SymPy / plain | sympy / plain SymPy |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        sp_ = r.get("sympy_plain_s")
        peer = (f"{sp_:.3f} | {sp_ / r['plain_s']:.1f}x | {r['sympy_s'] / sp_:.2f}x"
                if sp_ else "- | - | -")
        lines.append(f"| {r['cost']} | {r['dynamics']} | {r['m']} | {r['plain_s']:.3f} | "
                     f"{r['derive_s']:.3f} | {r['generate_s']:.3f} | {r['sympy_s']:.3f} | "
                     f"{r['sympy_s'] / r['plain_s']:.1f}x | {r['casadi_s']:.3f} | "
                     f"{r['casadi_s'] / r['plain_s']:.1f}x | {peer} |")
    return "\n".join(lines)


def compile_table(res: dict) -> str:
    lines = ["| cost | dynamics | m | backend | derive + generate s | compile s (CPU s) | "
             "total s | NAME.c bytes | total <= 5 s |", "|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        if "casadi_cc_s" not in r:
            continue
        for side in ("sympy", "casadi"):
            gen, cc = r[f"{side}_s"], r[f"{side}_cc_s"]
            lines.append(f"| {r['cost']} | {r['dynamics']} | {r['m']} | {side} | {gen:.2f} | "
                         f"{cc:.2f} ({r[f'{side}_cc_cpu_s']:.2f}) | {gen + cc:.2f} | "
                         f"{r[f'{side}_c_bytes']} | "
                         f"{'yes' if gen + cc <= COMPILE_AIM else 'no'} |")
    return "\n".join(lines)


def verdicts(res: dict) -> list[str]:
    out = []
    for r in res["rows"]:
        for side in ("sympy", "casadi"):
            ratio = r[f"{side}_s"] / r["plain_s"]
            if ratio > AIM:
                floor = ""
                if side == "sympy" and r.get("sympy_plain_s"):
                    floor = (f"; a plain SymPy script for the same kernels takes "
                             f"{r['sympy_plain_s'] / r['plain_s']:.1f}x")
                out.append(f"MISSED (generation, {r['cost']} {r['dynamics']} m={r['m']}): "
                           f"{side} derive+generate {ratio:.1f}x the plain CasADi script "
                           f"(> {AIM:g}x{floor})")
            if f"{side}_cc_s" in r and r[f"{side}_s"] + r[f"{side}_cc_s"] > COMPILE_AIM:
                out.append(f"MISSED (compile, {r['cost']} {r['dynamics']} m={r['m']}): {side} "
                           f"derive+generate+compile {r[f'{side}_s'] + r[f'{side}_cc_s']:.1f} s "
                           f"(> {COMPILE_AIM:g} s)")
    return out or [f"generation aims met (<= {AIM:g}x the plain CasADi script; "
                   f"derive+generate+compile <= {COMPILE_AIM:g} s)"]


def rows(res: dict) -> list[tuple]:
    """Rows for bench.run_all's one table."""
    out = []
    for r in res["rows"]:
        for side in ("sympy", "casadi"):
            ratio = r[f"{side}_s"] / r["plain_s"]
            out.append(("generation", f"{r['cost']} {r['dynamics']} m={r['m']}: {side} "
                        f"derive+generate / plain CasADi script ({r[f'{side}_s']:.2f} s / "
                        f"{r['plain_s']:.2f} s)", f"{ratio:.1f}x", f"<= {AIM:g}x", ratio <= AIM))
            if f"{side}_cc_s" in r:
                total = r[f"{side}_s"] + r[f"{side}_cc_s"]
                out.append(("generation", f"{r['cost']} {r['dynamics']} m={r['m']}: {side} "
                            f"derive+generate+compile", f"{total:.1f} s",
                            f"<= {COMPILE_AIM:g} s", total <= COMPILE_AIM))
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
        "artifact; casadi = the casadi backend from the Problem (the whole artifact, no "
        "SymPy); plain SymPy = bench/sympy_plain.py (the same kernels as the plain "
        "CasADi script, derived and printed by a hand-written SymPy script: what SymPy "
        "itself takes for this work).  plain and casadi: fastest of "
        f"{REPEATS}-{MAX_REPEATS} interleaved runs (more for short rows) after a warm-up; "
        "sympy and plain SymPy: one cold run each.", "",
        table(res), "",
        "Compile (issue 15 goal 4): the whole NAME.c, "
        f"`{' '.join(compiler())} {' '.join(STRICT_CFLAGS)} -c`, after derive + generate "
        "above.", "",
        compile_table(res), "", *[f"- {v}" for v in verdicts(res)], ""])
    print(md)
    if args.write:
        from bench.run_all import RESULTS, _replace_section
        old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
        RESULTS.write_text(_replace_section(old, SECTION, md))
        print(f"wrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
