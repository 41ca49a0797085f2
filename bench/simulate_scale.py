"""``tvswarm simulate`` end to end at scale (issue 28 item 1): the whole command (a child
process: start-up, derive, generate, compile, the C loop, metrics.json, trajectory files,
plots) against the C loop's own time in the same run (``wall_seconds`` of metrics.json,
the ``tvs_run`` call), N agents on bench.harness's jittered lattice (spacing 1, R = 1.6,
about 8 neighbours each) for 500 steps of dt = 1e-4 (a record at every step), with
``--no-checks`` and with the assumption checks (their default budget).

The phases come from the arrival times of the command's progress lines on stderr:
"before the loop" (start-up, derive, C generation and compilation, initial state) up to
"simulating ...", "C loop" up to "run completed", "metrics + files" up to "drawing the
plots", then "plots" to the end.  Peak RSS is the child's (``os.wait4``).

    python -m bench.simulate_scale [--agents 10000] [--steps 500] [--write]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

from bench.harness import SCALING_SPEC, lattice

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## Simulate at scale (issue 28 item 1)"
AIM = 3.0
MARKS = (("simulating ", "before the loop"), ("run completed", "C loop"),
         ("drawing the plots", "metrics + files"))


def spec_text(N: int, steps: int, dt: float = 1e-4) -> str:
    x = lattice(N, 1.0, seed=N)
    txt = SCALING_SPEC.format(N=N, box="3.0").replace(
        "[simulation]\n", f"[simulation]\nt_end = {steps * dt!r}\ndt = {dt!r}\n")
    return txt + "positions = [" + ", ".join(f"[{float(a)!r}, {float(b)!r}]" for a, b in x) + "]\n"


def run_once(spec: Path, out: Path, cache: Path, checks: bool) -> dict:
    cmd = [sys.executable, "-m", "verify.cli", "simulate", str(spec), "--out", str(out)]
    if not checks:
        cmd.append("--no-checks")
    env = {**os.environ, "TVSWARM_CACHE": str(cache), "PYTHONPATH": str(ROOT)}
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    arrivals: list[tuple[float, str]] = []

    def read():
        for line in proc.stderr:
            arrivals.append((time.perf_counter() - t0, line))
    th = threading.Thread(target=read)
    th.start()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    th.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}:\n"
                           + "".join(l for _, l in arrivals[-20:]))
    metrics = json.loads((out / "metrics.json").read_text())
    phases, last = {}, 0.0
    for mark, name in MARKS:
        at = next((t for t, l in arrivals if mark in l), None)
        if at is not None:
            phases[name], last = at - last, at
    phases["plots"] = wall - last
    return {"checks": checks, "wall_s": wall, "loop_s": metrics["wall_seconds"],
            "ratio": wall / metrics["wall_seconds"], "phases": phases,
            "rss_mb": usage.ru_maxrss / 1024, "status": metrics["status"],
            "lambda2_method": metrics["lambda2_method"], "load_before": load0,
            "load_after": os.getloadavg()[0]}


def run(N: int, steps: int) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="tvswarm-bench-simscale-") as tmp:
        spec = Path(tmp) / f"scale{N}.toml"
        spec.write_text(spec_text(N, steps))
        for checks in (False, True):
            label = "with checks" if checks else "--no-checks"
            print(f"  simulate_scale: N = {N}, {steps} steps, {label} ...", file=sys.stderr,
                  flush=True)
            rows.append(run_once(spec, Path(tmp) / f"out{int(checks)}",
                                 Path(tmp) / f"cache{int(checks)}", checks))
    return rows


def report(rows: list[dict], N: int, steps: int) -> str:
    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    names = [n for _, n in MARKS] + ["plots"]
    lines = [SECTION, "",
             f"`python -m bench.simulate_scale --agents {N} --steps {steps}` on {now}: "
             f"`tvswarm simulate` (whole process, cold cache) on N = {N} agents "
             f"(bench.harness's lattice, R = 1.6), {steps} steps, a record at every step, "
             f"against the C loop's own time (`wall_seconds` of the same run's "
             f"metrics.json).  Aim: whole command <= {AIM:g}x the C loop.", "",
             "| run | whole command s | C loop s | whole / C loop | aim | met | "
             + " | ".join(f"{n} s" for n in names) + " | peak RSS MB | status | load avg "
             "before / after |",
             "|---|---|---|---|---|---|" + "---|" * len(names) + "---|---|---|"]
    for r in rows:
        ph = " | ".join(f"{r['phases'].get(n, float('nan')):.2f}" for n in names)
        lines.append(f"| {'with checks' if r['checks'] else '--no-checks'} | {r['wall_s']:.2f} "
                     f"| {r['loop_s']:.2f} | {r['ratio']:.2f}x | <= {AIM:g}x | "
                     f"{'yes' if r['ratio'] <= AIM else '**MISSED**'} | {ph} | "
                     f"{r['rss_mb']:.0f} | {r['status']} | {r['load_before']:.2f} / "
                     f"{r['load_after']:.2f} |")
    lines += ["", f"λ₂: {rows[0]['lambda2_method']}."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=10000)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--write", action="store_true",
                    help=f"replace the '{SECTION}' section of bench/results.md")
    a = ap.parse_args(argv)
    md = report(run(a.agents, a.steps), a.agents, a.steps)
    print(md)
    if a.write:
        from bench.run_all import write_section
        write_section(SECTION, md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
