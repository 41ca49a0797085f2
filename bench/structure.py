"""φ arithmetic benchmark (issue 15 goal 1): generated φ_i vs a hand-written optimal
routine, and op counts against the minimal count and against CasADi.

Constant Hessian (bench.specs.dense(m), m = 6, 12, 24, double integrator and single
integrator, τ compiled in): ns per NAME_phi call of

* the generated C (default config: fused affine map, loops over static arrays for
  m >= SympyConfig.loop_min_m), and the same map forced unrolled / forced to loops,
* the previous generator (uncancelled φ_i, ``structure=False``: the LDLᵀ program
  printed with CSE),
* bench/optimal_phi.c, hand-written, with the fused matrices computed here by NumPy
  from Q alone (an independent derivation; its output is checked against the
  derivation's NumericTerms at one point),

all called from the same C loop (bench/driver.c's phi loop); each figure is the minimum
over 9 interleaved rounds (the machine may be shared); a variant whose C is the same as
the default's is not timed twice (the table says which).
The minimal op count is that of the hand-written routine: per agent call, each
argument w_k t + i (1 op for w_k = 1, else 2), one sin and one cos per k, and per row
the negation of v_r and one multiply and one add per nonzero entry of the fused
matrices H², H − H⁻¹W², H⁻¹W (double integrator); for the single integrator
φ = −τx − G u with G = τH⁻¹ and u_k = s_k + (w_k/τ) c_k (the two time columns of each k
are proportional: one column of G), so per k one multiply (none for q_k = 1) and one add
for u_k, per row
one multiply for −τ x_r, and one multiply and one add per nonzero entry of G.

Non-constant Hessian (bench.specs.dense(m, nonquadratic=True), m = 6, 12): the
"Total ops" of our φ_i before (uncancelled) and after (cancelled) against CasADi's
instruction count for the same φ_i (symbolic.casadi_terms, arithmetic and calls only).

Non-quadratic separable costs (bench.specs.smooth: log-cosh and softplus, m = 3, both
dynamics): ns per NAME_phi call of the generated C with and without the rewrite rules of
codegen.sympy.rewrite (``SympyConfig(rewrite=False)``: SymPy's sinh/cosh and second exp)
against bench/optimal_phi.c's hand-written routine (``-DOPT_SMOOTH``), aim <= 1.1x.
All routines are timed in process CPU time (a shared machine's waits excluded).

    python -m bench.structure [--quick] [--smooth-only] [--write]
    (--write: its section of results.md; with --smooth-only "Non-quadratic phi (issue 28)")
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import casadi as ca
import numpy as np

from bench import specs
from codegen.emit import generate
from codegen.sympy.config import SympyConfig
from symbolic.casadi_terms import casadi_functions
from symbolic.derive import derive
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec

HERE = Path(__file__).resolve().parent
CFLAGS = ["-std=c99", "-O2", "-pedantic", "-Wall", "-Wextra", "-Werror"]
DENSE_M = (6, 12, 24)
DYNAMICS = ("double", "single")
NQ_M = (6, 12)
#: bench.specs.smooth's dimension (separable log-cosh / softplus costs)
SMOOTH_M = 3
#: φ of the separable non-quadratic costs: the default (rewrite rules) and before them
SMOOTH_VARIANTS = {"generated": SympyConfig(constants="compiled"),
                   "before": SympyConfig(rewrite=False, constants="compiled")}
SECTION = "## Phi arithmetic (issue 15)"
SMOOTH_SECTION = "## Non-quadratic phi (issue 28)"
#: the compiled-in form (``--constants compiled``): the same signature as the
#: hand-written routine; a constant Hessian's fused kernel is the same text in both forms
_C = "compiled"
VARIANTS = {"generated": SympyConfig(constants=_C),
            "unrolled": SympyConfig(loop_min_m=10 ** 6, constants=_C),
            "loops": SympyConfig(loop_min_m=1, constants=_C),
            "previous": SympyConfig(structure=False, constants=_C)}


def phi_ops(c_text: str, name: str) -> int:
    """"Total ops" of NAME_phi (the largest agent function) in a generated NAME.c."""
    k = c_text.index(f"void {name}_phi(int i")
    head = c_text[:k]
    return int(re.findall(r"Total ops: (\d+)", head)[-1])


def _run(cmd, iters: int) -> float:
    out = subprocess.run([*cmd, str(iters)], check=True, capture_output=True, text=True).stdout
    return float(out.split()[0])


def _timed(exes: dict[str, list[str]], iters: int, rounds: int) -> dict[str, float]:
    """ns per call of each executable: the minimum over ``rounds`` rounds, each round
    running every executable once, interleaved (on a shared machine the minimum is the
    least disturbed run, and interleaving exposes every variant to the same load)."""
    best = {k: float("inf") for k in exes}
    for _ in range(rounds):
        for k, cmd in exes.items():
            best[k] = min(best[k], _run(cmd, iters))
    return best


def generated_build(der, config, work: Path) -> tuple[Path, int, float]:
    """(driver executable, Total ops of NAME_phi, compile seconds)."""
    name = der.problem.name
    work.mkdir(parents=True, exist_ok=True)
    generate(der, work, backend=config)
    exe = work / "bench"
    start = time.perf_counter()
    subprocess.run(["cc", *CFLAGS, f"-DNAME={name}", f"-DUNAME={name.upper()}",
                    f'-DHEADER="{name}.h"', f"-I{work}",
                    str(HERE / "driver.c"), str(work / f"{name}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    cc_s = time.perf_counter() - start
    return exe, phi_ops((work / f"{name}.c").read_text(), name), cc_s


#: τ of bench.specs.dense's single integrator (its [gains] tau)
TAU = 1.0


def fused_matrices(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, Bs, Bc, w): φ = −v + A x + Bs s + Bc c for bench.specs.dense(m) (module doc)."""
    H = 2.0 * specs.dense_matrix(m).astype(float)
    w = np.arange(1, m + 1, dtype=float)
    Hinv = np.linalg.inv(H)
    return -H @ H, -(H - Hinv @ np.diag(w ** 2)), -(Hinv @ np.diag(w)), w


def fused_single(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(G, q, w): φ = −τ x − G u, u_k = s_k + q_k c_k for bench.specs.dense(m,
    dynamics="single") (module doc)."""
    H = 2.0 * specs.dense_matrix(m).astype(float)
    w = np.arange(1, m + 1, dtype=float)
    return TAU * np.linalg.inv(H), w / TAU, w


def _argument_ops(w) -> int:
    return sum(1 if wk == 1 else 2 for wk in w)


def minimal_ops(m: int, dynamics: str = "double") -> int:
    if dynamics == "single":
        G, q, w = fused_single(m)
        combine = sum(1 if qk == 1 else 2 for qk in q)      # u_k = s_k + q_k c_k
        return _argument_ops(w) + 2 * m + combine + m + 2 * int(np.count_nonzero(G))
    A, Bs, Bc, w = fused_matrices(m)
    nnz = sum(int(np.count_nonzero(B)) for B in (A, Bs, Bc))
    return _argument_ops(w) + 2 * m + m + 2 * nnz


def _array(name: str, M: np.ndarray) -> str:
    rows = ",\n".join("  {" + ", ".join(repr(float(v)) for v in row) + "}" for row in M)
    return f"static const double {name}[{M.shape[0]}][{M.shape[1]}] = {{\n{rows}\n}};\n"


def _vector(name: str, v) -> str:
    return f"static const double {name}[{len(v)}] = {{{', '.join(repr(float(x)) for x in v)}}};\n"


def optimal_build(m: int, agents: int, work: Path, dynamics: str = "double") -> Path:
    head = f"#define OPT_M {m}\n#define OPT_N {agents}\n"
    if dynamics == "single":
        G, q, w = fused_single(m)
        data = (head + _vector("opt_w", w) + _vector("opt_q", q)
                + f"static const double opt_mtau = {-TAU!r};\n" + _array("opt_GT", -G.T))
        extra = ["-DOPT_SINGLE"]
    else:
        A, Bs, Bc, w = fused_matrices(m)
        data = (head + _vector("opt_w", w)
                + _array("opt_AT", A.T) + _array("opt_BsT", Bs.T) + _array("opt_BcT", Bc.T))
        extra = []
    return _hand_build(work, data, extra)


def smooth_build(kind: str, m: int, agents: int, work: Path, dynamics: str) -> Path:
    """bench/optimal_phi.c's φ_i for bench.specs.smooth(kind, m, dynamics=dynamics)."""
    data = (f"#define OPT_M {m}\n#define OPT_N {agents}\n"
            + _vector("opt_w", np.arange(1, m + 1, dtype=float)))
    extra = [f"-DOPT_SMOOTH={list(specs.SMOOTH).index(kind) + 1}"]
    if dynamics == "single":
        data += f"static const double opt_tau = {TAU!r};\n"
        extra.append("-DOPT_SINGLE")
    return _hand_build(work, data, extra)


def _hand_build(work: Path, data: str, extra: list[str]) -> Path:
    work.mkdir(parents=True, exist_ok=True)
    (work / "optimal_data.h").write_text(data)
    exe = work / "optimal"
    subprocess.run(["cc", *CFLAGS, *extra, f"-I{work}", '-DOPT_DATA="optimal_data.h"',
                    str(HERE / "optimal_phi.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    return exe


def optimal_agrees(exe: Path, der) -> float:
    """Max relative difference of the hand-written φ and the derivation's (NumericTerms)
    at one point per agent."""
    p = der.problem
    terms = NumericTerms.of(der)
    rng = np.random.default_rng(0)
    worst = 0.0
    for i in range(1, p.N + 1):
        t, x, v = 1.7 * i, rng.uniform(-2, 2, p.m), rng.uniform(-1, 1, p.m)
        args = [repr(float(a)) for a in (t, *x, *v)]
        out = subprocess.run([str(exe), "1", str(i), *args],
                             check=True, capture_output=True, text=True).stdout
        got = np.array([float(s) for s in out.split()])
        want = terms.phi(i, t, x, v)
        worst = max(worst, float(np.max(np.abs(got - want)) / np.max(np.abs(want))))
    return worst


def casadi_ops(problem, i: int = 1) -> int:
    """Arithmetic operations and calls of CasADi's φ_i (SX instructions other than
    inputs, outputs and constants)."""
    f = casadi_functions(problem, i)["phi_" + problem.dynamics]
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)


def run(quick: bool = False, smooth_only: bool = False) -> dict:
    iters = 20000 if quick else 200000
    reps = 1 if quick else 9
    dense_rows, nq_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for dyn, m in [] if smooth_only else [(d, m) for d in DYNAMICS for m in DENSE_M]:
            print(f"  structure: dense {dyn} m={m} ...", file=sys.stderr, flush=True)
            text = specs.dense(m, dynamics=dyn)
            der = derive(parse_spec(text))
            old = derive(parse_spec(text), cancelled=False)
            row = {"m": m, "dynamics": dyn, "minimal_ops": minimal_ops(m, dyn)}
            exes, same, texts = {}, {}, {}
            for label, cfg in VARIANTS.items():
                work = root / f"{dyn}{m}" / label
                exe, ops, cc_s = generated_build(old if label == "previous" else der, cfg, work)
                row[f"{label}_ops"], row[f"{label}_cc_s"] = ops, cc_s
                text = (work / f"{der.problem.name}.c").read_text()
                if text in texts:      # the same C as another variant: timed once
                    same[label] = texts[text]
                else:
                    texts[text] = label
                    exes[label] = [str(exe)]
            exe = optimal_build(m, der.problem.N, root / f"{dyn}{m}" / "optimal", dyn)
            exes["optimal"] = [str(exe)]
            row["optimal_rel_diff"] = optimal_agrees(exe, der)
            for label, ns in _timed(exes, iters, reps).items():
                row[f"{label}_ns"] = ns
            for label, twin in same.items():
                row[f"{label}_ns"] = row[f"{twin}_ns"]
            row["same_as_generated"] = sorted(k for k, v in same.items() if v == "generated")
            dense_rows.append(row)
        for m in () if smooth_only else NQ_M[:1] if quick else NQ_M:
            print(f"  structure: non-quadratic m={m} ...", file=sys.stderr, flush=True)
            text = specs.dense(m, nonquadratic=True)
            der = derive(parse_spec(text))
            old = derive(parse_spec(text), cancelled=False)
            row = {"m": m, "casadi_ops": casadi_ops(der.problem)}
            for label, d in (("new", der), ("previous", old)):
                work = root / f"nq{m}" / label
                generate(d, work, backend=SympyConfig(constants=_C))
                row[f"{label}_ops"] = phi_ops((work / f"{d.problem.name}.c").read_text(),
                                              d.problem.name)
            nq_rows.append(row)
        smooth_rows = [_smooth_row(kind, dyn, root, 5 * iters, reps)   # short calls: longer runs
                       for kind in specs.SMOOTH for dyn in DYNAMICS]
    return {"dense": dense_rows, "nonquadratic": nq_rows, "smooth": smooth_rows}


def _smooth_row(kind: str, dyn: str, root: Path, iters: int, reps: int) -> dict:
    """ns per NAME_phi of bench.specs.smooth(kind) generated with and without the
    rewrite rules (codegen.sympy.rewrite) against the hand-written routine."""
    print(f"  structure: {kind} {dyn} m={SMOOTH_M} ...", file=sys.stderr, flush=True)
    der = derive(parse_spec(specs.smooth(kind, SMOOTH_M, dynamics=dyn)))
    row = {"kind": kind, "dynamics": dyn, "m": SMOOTH_M}
    exes = {}
    for label, cfg in SMOOTH_VARIANTS.items():
        exe, row[f"{label}_ops"], _ = generated_build(der, cfg, root / f"{kind}{dyn}" / label)
        exes[label] = [str(exe)]
    exe = smooth_build(kind, SMOOTH_M, der.problem.N, root / f"{kind}{dyn}" / "optimal", dyn)
    exes["optimal"] = [str(exe)]
    row["optimal_rel_diff"] = optimal_agrees(exe, der)
    for label, ns in _timed(exes, iters, reps).items():
        row[f"{label}_ns"] = ns
    return row


def table(res: dict) -> str:
    head = ("dynamics", "m", "generated ns", "hand-written ns", "generated / hand-written",
            "unrolled ns", "loops ns", "previous ns", "previous / generated",
            "generated ops", "minimal ops", "ops / minimal", "previous ops",
            "generated cc s", "previous cc s", "hand-written vs NumericTerms (rel)")
    lines = ["Constant Hessian, bench.specs.dense(m) (τ compiled in):", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)] if res["dense"] else []
    for r in res["dense"]:
        g = r["generated_ns"]
        lines.append("| " + " | ".join([
            r.get("dynamics", "double"), str(r["m"]), f"{g:.1f}", f"{r['optimal_ns']:.1f}", f"{g / r['optimal_ns']:.2f}x",
            f"{r['unrolled_ns']:.1f}", f"{r['loops_ns']:.1f}", f"{r['previous_ns']:.1f}",
            f"{r['previous_ns'] / g:.2f}x", str(r["generated_ops"]), str(r["minimal_ops"]),
            f"{r['generated_ops'] / r['minimal_ops']:.3f}x", str(r["previous_ops"]),
            f"{r['generated_cc_s']:.2f}", f"{r['previous_cc_s']:.2f}",
            f"{r['optimal_rel_diff']:.1e}"]) + " |")
    same = [f"{_tag(r)}: {', '.join(r['same_as_generated'])}" for r in res["dense"]
            if r.get("same_as_generated")]
    if same:
        lines += ["", "Variants whose C is the default's (timed once, same figure): "
                  + "; ".join(same) + "."]
    if res["nonquadratic"]:
        lines += ["", "Non-constant Hessian, bench.specs.dense(m, nonquadratic=True), double "
                  "integrator (ops of NAME_phi):", "",
                  "| m | ours (cancelled) | ours before (uncancelled) | CasADi | ours / CasADi |",
                  "|---|---|---|---|---|"]
    for r in res["nonquadratic"]:
        lines.append(f"| {r['m']} | {r['new_ops']} | {r['previous_ops']} | {r['casadi_ops']} | "
                     f"{r['new_ops'] / r['casadi_ops']:.2f}x |")
    head = ("cost", "dynamics", "m", "generated ns", "hand-written ns",
            "generated / hand-written", "before the rewrite rules ns", "before / hand-written",
            "generated ops", "ops before", "hand-written vs NumericTerms (rel)")
    if not res.get("smooth"):
        return "\n".join(lines)
    lines += [""] if lines else []     # --smooth-only: this table alone
    lines += [f"Non-quadratic separable costs, bench.specs.smooth(kind, {SMOOTH_M}) (τ compiled "
              "in; before: SympyConfig(rewrite=False), SymPy's sinh/cosh and second exp):", "",
              "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in res.get("smooth", ()):
        o = r["optimal_ns"]
        lines.append("| " + " | ".join([
            r["kind"], r["dynamics"], str(r["m"]), f"{r['generated_ns']:.1f}", f"{o:.1f}",
            f"{r['generated_ns'] / o:.2f}x", f"{r['before_ns']:.1f}", f"{r['before_ns'] / o:.2f}x",
            str(r["generated_ops"]), str(r["before_ops"]), f"{r['optimal_rel_diff']:.1e}"]) + " |")
    return "\n".join(lines)


def _tag(r: dict) -> str:
    """``m=6`` (double integrator, the rows' first form) or ``single m=6``."""
    dyn = r.get("dynamics", "double")
    return f"m={r['m']}" if dyn == "double" else f"{dyn} m={r['m']}"


def _peer_verdicts(r: dict, tag: str, aim: float) -> list[str]:
    """Misses of one row against the hand-written routine: ns per call over ``aim``, or
    a hand-written φ that is not the derivation's."""
    out = []
    s = r["generated_ns"] / r["optimal_ns"]
    if s > aim:
        out.append(f"MISSED ({tag}): phi {s:.2f}x the hand-written routine's ns per call "
                   f"(aim <= {aim}x)")
    if r["optimal_rel_diff"] > 1e-9:
        out.append(f"MISSED ({tag}): the hand-written phi differs from the derivation by "
                   f"{r['optimal_rel_diff']:.1e} (relative)")
    return out


def verdicts(res: dict) -> list[str]:
    out = []
    for r in res["dense"]:
        q = r["generated_ops"] / r["minimal_ops"]
        if q > 1.1:
            out.append(f"MISSED (dense {_tag(r)}): phi ops {q:.2f}x the minimal count "
                       f"(aim <= 1.1x)")
        out += _peer_verdicts(r, f"dense {_tag(r)}", 1.2)
    for r in res.get("smooth", ()):
        out += _peer_verdicts(r, f"{r['kind']} {r['dynamics']}", 1.1)
    return out or ["all phi arithmetic aims met (ops <= 1.1x minimal, ns <= 1.2x hand-written; "
                   "non-quadratic ns <= 1.1x hand-written)"]


def rows(res: dict) -> list[tuple]:
    """Lines of bench.run_all's one table."""
    out = []
    for r in res["dense"]:
        q = r["generated_ops"] / r["minimal_ops"]
        s = r["generated_ns"] / r["optimal_ns"]
        out.append(("structure", f"dense {_tag(r)}: generated / hand-written, ns per NAME_phi "
                    f"call", f"{s:.2f}x", "<= 1.2x", s <= 1.2))
        out.append(("structure", f"dense {_tag(r)}: generated phi ops / minimal count "
                    f"({r['generated_ops']} / {r['minimal_ops']})", f"{q:.3f}x", "<= 1.1x", q <= 1.1))
        out.append(("structure", f"dense {_tag(r)}: previous generator / generated, ns per "
                    f"NAME_phi call", f"{r['previous_ns'] / r['generated_ns']:.2f}x", "", None))
    for r in res["nonquadratic"]:
        out.append(("structure", f"non-quadratic m={r['m']}: phi ops ours / CasADi's "
                    f"({r['new_ops']} / {r['casadi_ops']}; before the cancellation "
                    f"{r['previous_ops']})", f"{r['new_ops'] / r['casadi_ops']:.2f}x", "", None))
    for r in res.get("smooth", ()):
        s = r["generated_ns"] / r["optimal_ns"]
        out.append(("structure", f"{r['kind']} {r['dynamics']} m={r['m']}: generated / "
                    f"hand-written, ns per NAME_phi call (before the rewrite rules "
                    f"{r['before_ns'] / r['optimal_ns']:.2f}x)", f"{s:.2f}x", "<= 1.1x", s <= 1.1))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer iterations, one run each")
    ap.add_argument("--smooth-only", action="store_true",
                    help=f"only the non-quadratic separable costs, into '{SMOOTH_SECTION}'")
    ap.add_argument("--write", action="store_true",
                    help=f"replace the '{SECTION}' section of bench/results.md")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    start = time.perf_counter()
    res = run(args.quick, args.smooth_only)
    wall = time.perf_counter() - start
    load1 = os.getloadavg()
    section = SMOOTH_SECTION if args.smooth_only else SECTION
    flags = (" --quick" if args.quick else "") + (" --smooth-only" if args.smooth_only else "")
    md = "\n".join([
        section, "",
        f"`python -m bench.structure{flags} --write` on "
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {wall:.0f} s; load average (1 min) "
        f"before / after: {load0[0]:.2f} / {load1[0]:.2f} (the machine is shared: the ratios "
        f"compare routines timed one after the other in the same run).", "",
        table(res), "", *[f"- {v}" for v in verdicts(res)], ""])
    print(md)
    if args.write:
        from bench.run_all import RESULTS, _replace_section
        old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
        RESULTS.write_text(_replace_section(old, section, md))
        print(f"wrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
