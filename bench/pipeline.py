"""Pipeline benchmark: derive + generate + compile time vs state dimension m.

For a dense quadratic and a non-quadratic cost (bench.specs.dense, double integrator,
3 agents) at m = 1, 2, 4, 8, 16, 24, in one run:

* derive (parse + symbolic.derive), generate (codegen.emit.generate, sympy backend) and
  compile (``cc -std=c99 -O2 -c NAME.c``) times;
* the growth of the total: the exponent p of a log-log fit t ~ m^p over m >= 2, beside
  an exponential fit log t ~ a m; exponential blow-up is flagged when the exponential
  fit is the better one AND the last step t(24)/t(16) exceeds the power law's
  prediction (24/16)^p by more than 2x;
* peak memory: tracemalloc peak of derive + generate, in a separate pass (tracing slows
  Python down, so the timed pass is untraced; SymPy's cache is cleared before each
  pass so neither reuses the other's results), and the compiler's peak RSS
  (``os.wait4`` rusage of the cc process, which includes the cc1 it waits for).

Times are measured in the same run on the same machine; the results are the exponents
and ratios.

    python -m bench.pipeline [--quick]
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from sympy.core.cache import clear_cache

from bench import specs
from codegen.emit import generate
from symbolic.derive import derive
from symbolic.spec import parse_spec

MS = (1, 2, 4, 8, 16, 24)
MS_QUICK = (1, 2, 4, 8)
CASES = (("quadratic", False), ("non-quadratic", True))
CFLAGS = ("-std=c99", "-O2")


def compile_object(gen: Path, name: str) -> tuple[float, float]:
    """(seconds, peak RSS MiB) of compiling NAME.c to an object file."""
    cc = shlex.split(os.environ.get("CC", "").strip() or "cc")
    cmd = [*cc, *CFLAGS, "-c", str(gen / f"{name}.c"), "-o", str(gen / f"{name}.o")]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{shlex.join(cmd)} failed:\n{err}")
    return wall, usage.ru_maxrss / 1024.0


def measure(m: int, nonquadratic: bool, work: Path) -> dict:
    text = specs.dense(m, nonquadratic=nonquadratic)
    clear_cache()          # SymPy's cache: each m (and each pass) starts cold
    t0 = time.perf_counter()
    der = derive(parse_spec(text))
    t1 = time.perf_counter()
    gen = work / f"{der.problem.name}"
    generate(der, gen, backend="sympy")
    t2 = time.perf_counter()
    cc_s, cc_mib = compile_object(gen, der.problem.name)
    code = (gen / f"{der.problem.name}.c").stat().st_size
    # memory pass (traced, untimed)
    clear_cache()
    tracemalloc.start()
    try:
        der2 = derive(parse_spec(text))
        generate(der2, work / f"{der.problem.name}_traced", backend="sympy")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return {"m": m, "derive_s": t1 - t0, "generate_s": t2 - t1, "compile_s": cc_s,
            "total_s": t1 - t0 + t2 - t1 + cc_s, "python_peak_mib": peak / 2 ** 20,
            "cc_peak_mib": cc_mib, "code_bytes": code}


def fits(ms, ts) -> dict:
    """Power law and exponential fits of t(m) over m >= 2 (m = 1 is mostly fixed cost)."""
    ms, ts = np.asarray(ms, float), np.asarray(ts, float)
    keep = (ms >= 2) & (ts > 0)
    x, y = ms[keep], np.log(ts[keep])
    if x.size < 2:
        return {"exponent": math.nan, "power_rms": math.nan, "exp_rate": math.nan,
                "exp_rms": math.nan, "last_step": math.nan, "last_step_power": math.nan,
                "blowup": False}
    p, c = np.polyfit(np.log(x), y, 1)
    a, b = np.polyfit(x, y, 1)
    power_rms = float(np.sqrt(np.mean((p * np.log(x) + c - y) ** 2)))
    exp_rms = float(np.sqrt(np.mean((a * x + b - y) ** 2)))
    last = float(np.exp(y[-1] - y[-2]))
    last_power = float((x[-1] / x[-2]) ** p)
    return {"exponent": float(p), "power_rms": power_rms, "exp_rate": float(a),
            "exp_rms": exp_rms, "last_step": last, "last_step_power": last_power,
            "last_pair": (int(x[-2]), int(x[-1])),
            "blowup": bool(exp_rms < power_rms and last > 2 * last_power)}


def run(quick: bool = False) -> dict:
    ms = MS_QUICK if quick else MS
    out: dict = {"cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for label, nq in CASES:
            rows = []
            for m in ms:
                print(f"  pipeline: {label} m = {m} ...", file=sys.stderr, flush=True)
                rows.append(measure(m, nq, Path(tmp) / label))
            stage = {s: fits([r["m"] for r in rows], [r[f"{s}_s"] for r in rows])["exponent"]
                     for s in ("derive", "generate", "compile")}
            out["cases"][label] = {"rows": rows,
                                   "fit": fits([r["m"] for r in rows], [r["total_s"] for r in rows]),
                                   "stage_exponents": stage}
    out["python_peak_mib"] = max(r["python_peak_mib"] for c in out["cases"].values()
                                 for r in c["rows"])
    out["cc_peak_mib"] = max(r["cc_peak_mib"] for c in out["cases"].values() for r in c["rows"])
    return out


def table(res: dict) -> str:
    lines = ["| cost | m | derive s | generate s | compile s | total s | total / total(m=1) | "
             "NAME.c bytes | tracemalloc peak MiB | cc peak RSS MiB |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, c in res["cases"].items():
        base = c["rows"][0]["total_s"]
        for r in c["rows"]:
            lines.append(f"| {label} | {r['m']} | {r['derive_s']:.3f} | {r['generate_s']:.3f} | "
                         f"{r['compile_s']:.3f} | {r['total_s']:.3f} | {r['total_s'] / base:.1f}x | "
                         f"{r['code_bytes']} | {r['python_peak_mib']:.1f} | {r['cc_peak_mib']:.1f} |")
    lines.append("")
    lines.append("| cost | exponent p (t ~ m^p, m >= 2) | per stage p: derive / generate / compile | "
                 "rms log-residual power / exponential | last step t(b)/t(a) vs (b/a)^p | blow-up |")
    lines.append("|---|---|---|---|---|---|")
    for label, c in res["cases"].items():
        f, s = c["fit"], c["stage_exponents"]
        pair = f.get("last_pair", ("?", "?"))
        lines.append(f"| {label} | {f['exponent']:.2f} | {s['derive']:.2f} / {s['generate']:.2f} / "
                     f"{s['compile']:.2f} | {f['power_rms']:.3f} / {f['exp_rms']:.3f} | "
                     f"t({pair[1]})/t({pair[0]}) = {f['last_step']:.2f} vs {f['last_step_power']:.2f} | "
                     f"{'YES' if f['blowup'] else 'no'} |")
    return "\n".join(lines)


def verdicts(res: dict) -> list[str]:
    out = []
    for label, c in res["cases"].items():
        f = c["fit"]
        if f["blowup"]:
            out.append(f"MISSED (pipeline, {label}): exponential growth in m (exp fit rms "
                       f"{f['exp_rms']:.3f} < power fit {f['power_rms']:.3f}, last step "
                       f"{f['last_step']:.2f}x vs {f['last_step_power']:.2f}x)")
        big = [r for r in c["rows"] if r["m"] == 24]
        if big and big[0]["compile_s"] > 5:
            out.append(f"MISSED (pipeline, {label}): m=24 NAME.c compiles in "
                       f"{big[0]['compile_s']:.1f} s (> 5 s)")
    return out or ["pipeline aims met (polynomial growth in m, no exponential blow-up"
                   + (", m=24 compiles < 5 s)" if any(r["m"] == 24 for c in res["cases"].values()
                                                   for r in c["rows"]) else ")")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="m up to 8")
    args = ap.parse_args(argv)
    res = run(args.quick)
    print(table(res))
    print("\n".join(verdicts(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
