"""Harness benchmark: agent-steps per second of the C loop vs the NumPy reference
(same scenario, same process), vs the controller-only limit, and per-step cost vs N at
fixed density.

    python -m bench.harness [--quick] [--write]   (--write: its section of results.md)

Controller-only limit (issue 15 goal 2): 1 / (s per NAME_control call) with the same
neighbours, i.e. tvs_control_loop (verify/sim/harness/sim.c) calling NAME_control for
every agent at the start state, no neighbour search, no records.  The ratio harness
agent-steps/s / that limit (the same number of agent-steps each) is measured
alternately REPEATS times (best of each: the machine is shared) for paper_single,
paper_double (Euler) and the scaling cost at N = 10^4 (10^3 with --quick) with the
cell grid, by the calling thread's CPU time (the aims, >= 0.7x and >= 0.5x, are
judged on it: a wall clock of a run preempted by another session counts that
session's work) and, for reference, by the wall clock.

Scaling uses a paper-like cost shared by all agents, f = (rx - sin .2t)^2 +
(ry - cos .2t)^2 (so one generated function serves every agent), R = 1.6, d = 0.5,
N agents on a jittered square lattice of spacing 1 (about 8 neighbours each, the
density fixed), so the square's side grows as sqrt(N).  (With the paper's R = 5 a
dense start has initial pairs close to R, whose barrier forces blow up at dt = 1e-4.)  The fitted exponent p of cost/step ~ N^p should be
about 1 (a cell grid, not all pairs).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from bench import specs
from symbolic.derive import derive
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec
from verify.sim.harness.loader import control_loop, load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build
from verify.sim.reference import simulate_reference

SECTION = "## Harness speed (issue 15)"

SCALING_SPEC = '''name = "scale{N}"
dynamics = "single"
agents = {N}
state = ["rx", "ry"]
cost = "(rx - sin(0.2*t))**2 + (ry - cos(0.2*t))**2"
[gains]
alpha = 2.0
beta = 5.0
tau = 1.0
[swarm]
radius = 1.6
spacing = 0.5
[simulation]
initial_box = {box}
'''


def c_vs_reference(work: Path, steps: int) -> dict:
    p = parse_spec(specs.paper("paper_single"))
    der = derive(p)
    lib = load_harness(generate_and_build(der, work / "paper_single"), p.name)
    x0, _ = initial_state(p)
    dt = 1e-4
    T = steps * dt
    c = simulate(lib, x0, None, T, dt, steps, "euler")
    ref = NumericTerms(der)
    start = time.perf_counter()
    ref_steps = max(50, steps // 100)
    simulate_reference(ref.phi, ref.potential_grad, x0, None, ref_steps * dt, dt, ref_steps,
                       p.gains.alpha, p.gains.beta, p.swarm.R, "single", d=p.swarm.d)
    ref_wall = time.perf_counter() - start
    c_rate = p.N * c.steps / c.wall_seconds
    r_rate = p.N * ref_steps / ref_wall
    return {"c_agent_steps_per_s": c_rate, "ref_agent_steps_per_s": r_rate, "ratio": c_rate / r_rate}


#: harness and controller-only loop run alternately this many times; the best of each
REPEATS = 5
#: aims of issue 15 goal 2: harness agent-steps/s over the controller-only limit
LIMIT_AIM = {"paper_single": 0.7, "paper_double": 0.7, "grid": 0.5}


def vs_limit(lib, case: str, x0, v0, steps: int) -> dict:
    """Harness agent-steps/s (Euler, records only at the ends) over the controller-only
    limit at the start state (the same number of agent-steps), best of REPEATS
    alternate runs each, by this thread's CPU time (what the aims are judged on: on the
    shared machine a preempted run's wall clock counts other sessions' work) and by
    the wall clock."""
    N = x0.shape[0]
    h_cpu = h_wall = l_cpu = l_wall = 0.0
    for _ in range(REPEATS):
        tr = simulate(lib, x0, v0, steps * 1e-4, 1e-4, steps, "euler")
        h_wall = max(h_wall, N * tr.steps / tr.wall_seconds)
        h_cpu = max(h_cpu, N * tr.steps / max(tr.extra["cpu_seconds"], 1e-9))
        _, cpu = control_loop(lib, x0, v0, 0.0, steps, clock="cpu")
        l_cpu = max(l_cpu, N * steps / max(cpu, 1e-9))
        _, wall = control_loop(lib, x0, v0, 0.0, steps)
        l_wall = max(l_wall, N * steps / wall)
    return {"case": case, "N": N, "steps": steps, "harness_agent_steps_per_s": h_cpu,
            "limit_agent_steps_per_s": l_cpu, "ratio": h_cpu / l_cpu,
            "wall_ratio": h_wall / l_wall,
            "aim": LIMIT_AIM[case if case in LIMIT_AIM else "grid"]}


def limits(work: Path, quick: bool) -> list[dict]:
    rows = []
    for name in ("paper_single", "paper_double"):
        p = parse_spec(specs.paper(name))
        lib = load_harness(generate_and_build(derive(p), work / f"limit_{name}"), p.name)
        x0, v0 = initial_state(p)
        rows.append(vs_limit(lib, name, x0, v0 if p.dynamics == "double" else None,
                             5000 if quick else 50000))
    N = 1000 if quick else 10000
    p = parse_spec(SCALING_SPEC.format(N=N, box="3.0"))
    print(f"  harness vs controller limit: N = {N} ...", file=sys.stderr, flush=True)
    lib = load_harness(generate_and_build(derive(p), work / f"limit_{p.name}"), p.name)
    rows.append(vs_limit(lib, f"grid N={N}", lattice(N, 1.0, seed=N), None, 20 if quick else 60))
    return rows


def scaling(work: Path, Ns, steps_for) -> list[dict]:
    rows = []
    for N in Ns:
        p = parse_spec(SCALING_SPEC.format(N=N, box="3.0"))
        print(f"  harness scaling: N = {N} ...", file=sys.stderr, flush=True)
        der = derive(p)
        lib = load_harness(generate_and_build(der, work / p.name), p.name)
        x0 = lattice(N, 1.0, seed=N)
        steps = steps_for(N)
        tr = simulate(lib, x0, None, steps * 1e-4, 1e-4, steps, "euler")
        rows.append({"N": N, "steps": tr.steps, "s_per_step": tr.wall_seconds / max(1, tr.steps),
                     "neighbour_pairs": int(tr.edges[0]), "status": tr.status})
    return rows


def lattice(N: int, spacing: float, seed: int) -> np.ndarray:
    side = math.ceil(math.sqrt(N))
    k = np.arange(N)
    x = np.stack([k % side, k // side], axis=1) * spacing
    return x + np.random.default_rng(seed).uniform(-0.05, 0.05, x.shape) * spacing


def fitted_exponent(rows) -> float:
    rows = [r for r in rows if r["status"] == "ok"]
    N = np.log([r["N"] for r in rows])
    c = np.log([r["s_per_step"] for r in rows])
    return float(np.polyfit(N, c, 1)[0])


def run(quick: bool = False) -> dict:
    Ns = (10, 100, 1000) if quick else (10, 100, 1000, 10000)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        cmp = c_vs_reference(work, 5000 if quick else 50000)
        lim = limits(work, quick)
        rows = scaling(work, Ns, lambda N: max(20, int(2e5 / N)) if not quick else max(10, int(2e4 / N)))
    return {"compare": cmp, "limit": lim, "scaling": rows, "exponent": fitted_exponent(rows)}


def report(res: dict) -> str:
    c = res["compare"]
    lines = ["| measure | value |", "|---|---|",
             f"| C harness agent-steps/s (paper_single) | {c['c_agent_steps_per_s']:.3g} |",
             f"| NumPy reference agent-steps/s | {c['ref_agent_steps_per_s']:.3g} |",
             f"| ratio C / reference | {c['ratio']:.0f}x |", "",
             "| case | N | steps | harness agent-steps/s (CPU) | controller-only limit (CPU) | "
             "harness / limit (CPU) | (wall clock) | aim |", "|---|---|---|---|---|---|---|---|",
             *[f"| {r['case']} | {r['N']} | {r['steps']} | {r['harness_agent_steps_per_s']:.3g} "
               f"| {r['limit_agent_steps_per_s']:.3g} | {r['ratio']:.2f}x "
               f"| {r['wall_ratio']:.2f}x | >= {r['aim']}x |"
               for r in res.get("limit", [])], "",
             "| N | steps | s/step | s/step/N | neighbour pairs | status |", "|---|---|---|---|---|---|"]
    for r in res["scaling"]:
        lines.append(f"| {r['N']} | {r['steps']} | {r['s_per_step']:.3g} | "
                     f"{r['s_per_step'] / r['N']:.3g} | {r['neighbour_pairs']} | {r['status']} |")
    lines.append(f"\nfitted exponent of per-step cost vs N: {res['exponent']:.2f} (aim about 1)")
    return "\n".join(lines)


def verdicts(res: dict) -> list[str]:
    out = []
    if res["compare"]["ratio"] < 100:
        out.append(f"MISSED: C harness only {res['compare']['ratio']:.0f}x the NumPy reference (aim 100x)")
    if res["exponent"] > 1.25:
        out.append(f"MISSED: per-step cost grows as N^{res['exponent']:.2f} (aim about linear)")
    for r in res.get("limit", []):
        if r["ratio"] < r["aim"]:
            out.append(f"MISSED: harness at {r['ratio']:.2f}x the controller-only limit for "
                       f"{r['case']} (aim >= {r['aim']}x)")
    return out or ["harness aims met (>= 100x the reference, about linear in N, "
                   "at the controller-only limit's aims)"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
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
        f"`python -m bench.harness{' --quick' if args.quick else ''} --write` on "
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {wall:.0f} s; load average (1 min) "
        f"before / after: {load0[0]:.2f} / {load1[0]:.2f} (the machine is shared: harness "
        f"and controller-only loop alternate, best of {REPEATS} each; the ratios by CPU "
        f"time of the calling thread, the wall clock's alongside).", "",
        report(res), "", *[f"- {v}" for v in verdicts(res)], ""])
    print(md)
    if args.write:
        from bench.run_all import RESULTS, _replace_section
        old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
        RESULTS.write_text(_replace_section(old, SECTION, md))
        print(f"wrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
