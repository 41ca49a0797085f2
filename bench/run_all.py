"""Every benchmark in bench/ (``make bench``): one table of ratios, each measured side by
side in the same run, the aims that are missed, and bench/results.md.

    python -m bench.run_all [--quick] [--only controller,harness,pipeline]
                            [--sweep | --sweep-only] [--sweep-scale | --sweep-scale-only]
                            [--no-write]

* bench.controller: ns per NAME_phi / NAME_control call of the sympy C backend vs the
  casadi C backend, sympy.lambdify + NumPy and a CasADi Function called from Python;
* bench.structure: φ arithmetic (issue 15): ns per NAME_phi call of the generated C vs a
  hand-written routine with precomputed matrices (bench/optimal_phi.c) and vs the previous
  generator, op counts vs the minimal count (dense quadratic m = 6, 12, 24) and vs CasADi's
  (non-quadratic);
* bench.harness: agent-steps/s of the C loop vs the NumPy reference and vs the
  controller-only limit (paper_single, paper_double, the cell grid at N = 10^4), per-step
  cost vs N (10 .. 10000) and its fitted exponent;
* bench.pipeline: derive + generate + compile time vs state dimension m, growth exponent
  and a check for exponential blow-up;
* bench.generation: derive + generate time of tvswarm (sympy backend, and the casadi
  backend from a Problem) vs a plain CasADi script on the same φ (bench/casadi_plain.py),
  dense m = 6, 12, 24, both dynamics (issue 15 goal 3);
* bench.checks: first-result latency of derive, simulate and check on a 2-D log-cosh cost
  with 6 agents, cold vs warm assumption cache vs --no-checks (issue 14 item 4);
* bench.footprint: .text/.data/.bss and worst stack per function of the generated C of
  both examples and backends on the host and a Cortex-M4F (codegen.footprint, the table
  of ``tvswarm codegen --report``; issue 13 item 4).

Each benchmark runs in its own Python process, so its memory figures are its own:
the process's peak RSS (``RUSAGE_SELF``), the peak RSS of the compilers and C drivers
it ran (``RUSAGE_CHILDREN``) and a tracemalloc peak of its Python work.  Tracing slows
Python down, which would flatter the C-vs-Python ratios, so the tracemalloc figure
comes from a separate traced pass (the ``--quick`` size for controller and harness;
bench.pipeline traces derive + generate per m itself).

``--sweep`` also runs the 20 x 5 x 100-run gain sweep of examples/paper_single.toml
(``tvswarm sweep``) and rewrites the "## Sweep" section of results.md; without it, that
section of the existing results.md is kept.  ``--sweep-only`` runs just the sweep and
replaces that section, keeping the rest of results.md.

``--sweep-scale`` also runs bench.sweep_scale (runs/s of one sweep on a local cluster of 1
and of 2 worker processes, through an external ``dask scheduler`` with 2 ``dask worker``
processes, and with ``--run-timeout``; a few minutes) and rewrites the "## Sweep scale"
section; ``--sweep-scale-only`` runs just that and replaces that section.  Without either,
the existing section is kept.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results.md"
BENCHES = ("controller", "structure", "harness", "pipeline", "generation", "checks",
           "footprint")
SWEEP_SECTION = "## Sweep"
SCALE_SECTION = "## Sweep scale"
SWEEP_GRID = "beta=1:40:20,alpha=0:10:5"
SWEEP_SEEDS = 100


# ---------------------------------------------------------------------------
# one benchmark in a child process
# ---------------------------------------------------------------------------


def child(name: str, quick: bool) -> dict:
    mod = importlib.import_module(f"bench.{name}")
    start = time.perf_counter()
    result = mod.run(quick)
    wall = time.perf_counter() - start
    mem = {"process_peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
           "children_peak_rss_mib":
               resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}
    if name == "pipeline":
        mem["tracemalloc_peak_mib"] = result["python_peak_mib"]
        mem["tracemalloc_pass"] = "derive + generate per m (own pass)"
    elif name == "checks":      # the commands run in child processes: nothing to trace here
        mem["tracemalloc_peak_mib"] = None
        mem["tracemalloc_pass"] = "not traced: the commands run in child processes"
    elif name == "generation":  # ratios of times; a traced pass would be minutes
        mem["tracemalloc_peak_mib"] = None
        mem["tracemalloc_pass"] = "not traced (bench.pipeline traces derive + generate)"
    elif name == "structure":   # ratios of C routines; a second (traced) pass adds nothing
        mem["tracemalloc_peak_mib"] = None
        mem["tracemalloc_pass"] = "not traced"
    else:
        print(f"  {name}: tracemalloc pass (--quick size) ...", file=sys.stderr, flush=True)
        tracemalloc.start()
        try:
            mod.run(True)
            mem["tracemalloc_peak_mib"] = tracemalloc.get_traced_memory()[1] / 2 ** 20
        finally:
            tracemalloc.stop()
        mem["tracemalloc_pass"] = "separate --quick pass"
    return {"name": name, "result": result, "memory": mem, "wall_s": wall,
            "verdicts": mod.verdicts(result)}


def run_child(name: str, quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{name}.json"
        cmd = [sys.executable, "-m", "bench.run_all", "--child", name, "--json-out", str(out)]
        if quick:
            cmd.append("--quick")
        print(f"[bench] {name}{' (quick)' if quick else ''} ...", file=sys.stderr, flush=True)
        subprocess.run(cmd, check=True, cwd=ROOT)
        return json.loads(out.read_text())


# ---------------------------------------------------------------------------
# the one table
# ---------------------------------------------------------------------------


def _x(v: float, digits: int = 2) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}f}x" if v < 10 else f"{v:.0f}x"


def rows_controller(res: dict) -> list[tuple]:
    out = []
    for r in res["result"]:
        s = r["sympy_phi_ns"]
        c = r["casadi_phi_ns"] / s
        out.append(("controller", f"{r['case']}: casadi C / sympy C, ns per NAME_phi call",
                    _x(c), ">= 1x (sympy at least as fast)", c >= 1))
        lam = r["lambdify_ns"] / s
        out.append(("controller", f"{r['case']}: lambdify+NumPy / sympy C, ns per phi call",
                    _x(lam), ">= 100x", lam >= 100))
        out.append(("controller", f"{r['case']}: CasADi-from-Python / sympy C, ns per phi call",
                    _x(r["casadi_py_ns"] / s), "", None))
        out.append(("controller", f"{r['case']}: casadi C / sympy C, ns per NAME_control call",
                    _x(r["casadi_control_ns"] / r["sympy_control_ns"]), "", None))
        for b in ("sympy", "casadi"):   # issue 13: NAME_params at run time vs compiled in
            if f"{b}_compiled_phi_ns" not in r:
                continue
            for what in ("phi", "control"):
                q = r[f"{b}_{what}_ns"] / r[f"{b}_compiled_{what}_ns"]
                out.append(("controller", f"{r['case']}: {b} C run-time params / compiled-in, "
                            f"ns per NAME_{what} call ({r[f'{b}_{what}_ns']:.1f} vs "
                            f"{r[f'{b}_compiled_{what}_ns']:.1f})", _x(q), "<= 1.15x", q <= 1.15))
        if r["m"] == 24:
            cs = r["sympy_compile_s"]
            out.append(("controller", f"{r['case']}: compile time of the sympy C (with driver), "
                        f"casadi / sympy {r['casadi_compile_s'] / cs:.2f}x",
                        f"{cs:.2f} s", "< 5 s on this machine", cs < 5))
    return out


def rows_harness(res: dict) -> list[tuple]:
    r = res["result"]
    c = r["compare"]
    sc = [s for s in r["scaling"] if s["status"] == "ok"]
    out = [("harness", "C harness / NumPy reference, agent-steps per s (paper_single)",
            _x(c["ratio"]), ">= 100x", c["ratio"] >= 100),
           ("harness", f"per-step cost ~ N^p, fitted p over N = "
                       f"{', '.join(str(s['N']) for s in sc)}",
            f"{r['exponent']:.2f}", "about 1 (<= 1.25)", r["exponent"] <= 1.25)]
    for lim in r.get("limit", []):
        out.append(("harness", f"{lim['case']}: harness / controller-only limit, agent-steps "
                    f"per s (Euler)", _x(lim["ratio"]), f">= {lim['aim']}x",
                    lim["ratio"] >= lim["aim"]))
    if len(sc) >= 2:
        a, b = sc[0], sc[-1]
        ratio = (b["s_per_step"] / b["N"]) / (a["s_per_step"] / a["N"])
        out.append(("harness", f"cost per agent-step at N = {b['N']} / at N = {a['N']}",
                    _x(ratio), "", None))
    return out


def rows_pipeline(res: dict) -> list[tuple]:
    out = []
    for label, c in res["result"]["cases"].items():
        f = c["fit"]
        s = c["stage_exponents"]
        rows = c["rows"]
        ms = [r["m"] for r in rows]
        out.append(("pipeline", f"{label} cost: derive+generate+compile time ~ m^p, fitted p "
                    f"(m = {', '.join(str(m) for m in ms if m >= 2)}; derive {s['derive']:.2f}, "
                    f"generate {s['generate']:.2f}, compile {s['compile']:.2f})",
                    f"{f['exponent']:.2f}", "polynomial", not f["blowup"]))
        pair = f.get("last_pair") or ["?", "?"]
        out.append(("pipeline", f"{label} cost: t(m={pair[1]}) / t(m={pair[0]}) vs the power "
                    f"law's ({pair[1]}/{pair[0]})^p = {f['last_step_power']:.2f}x; log-residual "
                    f"rms power {f['power_rms']:.3f} vs exponential {f['exp_rms']:.3f}",
                    _x(f["last_step"]), "no exponential blow-up", not f["blowup"]))
        base = next((r for r in rows if r["m"] == 2), rows[0])
        top = rows[-1]
        out.append(("pipeline", f"{label} cost: total time at m = {top['m']} / at m = {base['m']}",
                    _x(top["total_s"] / base["total_s"]), "", None))
    return out


def rows_memory(results: list[dict]) -> list[tuple]:
    out = []
    for r in results:
        m = r["memory"]
        out.append((r["name"], f"peak memory: tracemalloc peak of the Python work "
                    f"({m['tracemalloc_pass']}) / process peak RSS / compilers' and C "
                    f"drivers' peak RSS",
                    f"{_mib(m['tracemalloc_peak_mib'])} / {m['process_peak_rss_mib']:.0f} / "
                    f"{m['children_peak_rss_mib']:.0f} MiB", "", None))
    return out


def _mib(v) -> str:
    return "n/a" if v is None else f"{v:.0f}"


def rows_checks(res: dict) -> list[tuple]:
    from bench import checks
    return checks.rows(res["result"])


def rows_structure(res: dict) -> list[tuple]:
    from bench import structure
    return structure.rows(res["result"])


def rows_generation(res: dict) -> list[tuple]:
    from bench import generation
    return generation.rows(res["result"])


def rows_footprint(res: dict) -> list[tuple]:
    from bench import footprint
    return footprint.rows(res["result"])


ROWS = {"controller": rows_controller, "structure": rows_structure,
        "harness": rows_harness, "pipeline": rows_pipeline, "checks": rows_checks,
        "generation": rows_generation, "footprint": rows_footprint}


def one_table(results: list[dict]) -> str:
    rows = []
    for r in results:
        rows += ROWS[r["name"]](r)
    rows += rows_memory(results)
    lines = ["| benchmark | measure (both sides measured in the same run) | value | aim | met |",
             "|---|---|---|---|---|"]
    for bench, what, value, aim, met in rows:
        mark = "" if met is None else ("yes" if met else "**MISSED**")
        lines.append(f"| {bench} | {what} | {value} | {aim} | {mark} |")
    return "\n".join(lines)


def missed(results: list[dict]) -> list[str]:
    out = []
    for r in results:
        out += [v for v in r["verdicts"] if v.startswith("MISSED")]
    return out


def details(results: list[dict]) -> str:
    parts = []
    for r in results:
        mod = importlib.import_module(f"bench.{r['name']}")
        render = getattr(mod, "table", None) or getattr(mod, "report")
        res = r["result"]
        parts.append(f"### bench.{r['name']} (wall {r['wall_s']:.0f} s)\n\n{render(res)}\n")
        parts.append("\n".join(f"- {v}" for v in r["verdicts"]) + "\n")
    return "\n".join(parts)


# ---------------------------------------------------------------------------
# machine
# ---------------------------------------------------------------------------


def machine() -> list[str]:
    mem = "?"
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                mem = f"{int(line.split()[1]) / 2 ** 20:.1f} GiB"
    except OSError:
        pass
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        cc = subprocess.run([os.environ.get("CC", "cc"), "--version"], capture_output=True,
                            text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        cc = "?"
    return [f"- platform: {platform.platform()}",
            f"- CPU: {cpu}; os.cpu_count() = {os.cpu_count()}",
            f"- memory (MemTotal, /proc/meminfo): {mem}",
            f"- compiler (`cc --version`): {cc}",
            f"- Python {platform.python_version()}"]


# ---------------------------------------------------------------------------
# sweep section
# ---------------------------------------------------------------------------


def run_sweep_bench(out: Path, seeds: int = SWEEP_SEEDS, grid: str = SWEEP_GRID) -> str:
    """Run the paper_single gain sweep with the tvswarm CLI and describe it."""
    tvswarm = Path(sys.executable).with_name("tvswarm")
    cmd = [str(tvswarm) if tvswarm.exists() else sys.executable,
           *([] if tvswarm.exists() else ["-m", "verify.cli"]),
           "sweep", "examples/paper_single.toml", "--grid", grid, "--seeds", str(seeds),
           "--out", str(out)]
    print(f"[bench] sweep: {' '.join(cmd[1:])} ...", file=sys.stderr, flush=True)
    load0 = os.getloadavg()
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    load1 = os.getloadavg()
    if proc.returncode != 0:
        raise RuntimeError(f"sweep failed:\n{proc.stdout}\n{proc.stderr}")
    meta = json.loads((out / "sweep.json").read_text())
    with open(out / "runs.csv", newline="") as f:
        runs = list(csv.DictReader(f))
    with open(out / "summary.csv", newline="") as f:
        summary = list(csv.DictReader(f))
    first = next(ln for ln in proc.stdout.splitlines() if " runs (" in ln)
    run_s = sorted(float(r["run_seconds"]) for r in runs)
    sim_s = sorted(float(r["wall_seconds"]) for r in runs if r["wall_seconds"])
    total_run = sum(run_s)
    import re
    mt = re.search(r"Dask part ([0-9.]+) s on (\d+) worker", first)
    dask_wall, workers = (float(mt.group(1)), int(mt.group(2))) if mt else (math.nan, 0)
    bound = next(iter(meta["bounds"].values()))
    cfg = meta["config"]
    ok = sum(r["status"] == "ok" for r in runs)
    lines = [SWEEP_SECTION, "",
             f"`tvswarm sweep examples/paper_single.toml --grid '{grid}' --seeds {seeds} "
             f"--out {out.relative_to(ROOT) if out.is_relative_to(ROOT) else out}` "
             f"(defaults t_end = {cfg['t_end']:g}, dt = {cfg['dt']:g}, {cfg['integrator']}, "
             f"record_every = {cfg['record_every']}); measured {datetime.now(timezone.utc):%Y-%m-%d}.",
             "",
             "| measure | value |", "|---|---|",
             f"| runs (grid points x seeds) | {len(runs)} ({len(summary)} x {seeds}); "
             f"{ok} with status ok |",
             f"| wall time of the command (derive, compile once, certify, Dask, figures) | "
             f"{wall:.0f} s |",
             f"| Dask part (first submit to last result) | {dask_wall:.0f} s on {workers} "
             f"local worker processes |",
             f"| sum of per-run times (simulate + metrics) / Dask part | "
             f"{total_run / dask_wall:.2f}x (parallel speed-up on {workers} workers) |",
             f"| median per run: C simulation / simulate + metrics | "
             f"{sim_s[len(sim_s) // 2] * 1e3:.0f} ms / {run_s[len(run_s) // 2] * 1e3:.0f} ms |",
             f"| load average (1 min) before / after (shared machine) | "
             f"{load0[0]:.2f} / {load1[0]:.2f} |",
             f"| certified beta bound, beta >= max_i,t ‖phi_i‖₁ over "
             f"{bound['region'].replace('|', chr(92) + '|')} | "
             f"{bound['certified']:.4g} (weaker ‖phi_i‖_inf: {bound['weaker']:.4g}) |"]
    sampled = max(_num(s["required_beta_sampled"]) for s in summary)
    lines.append(f"| beta required along the simulated runs (max ‖phi_i‖₁ over all runs) | "
                 f"{sampled:.4g} |")
    lines += ["", f"Median over the {seeds} seeds of the tail maximum of W (the potential of the "
              "formation, Theorem theoremswarm's Lyapunov function; the formation is reached "
              "where it settles near its minimum) and of the tail maximum centre error "
              "‖x̄ − x*‖, per grid point:", ""]
    alphas = sorted({_num(s["alpha"]) for s in summary})
    betas = sorted({_num(s["beta"]) for s in summary})
    idx = {(_num(s["alpha"]), _num(s["beta"])): s for s in summary}
    lines.append("| beta | " + " | ".join(f"W, alpha={a:g}" for a in alphas) + " | " +
                 " | ".join(f"centre err, alpha={a:g}" for a in alphas) + " | share ok |")
    lines.append("|---" * (2 * len(alphas) + 2) + "|")
    for b in betas:
        cells = [f"{_num(idx[(a, b)]['W_tail_median']):.3g}" for a in alphas]
        cells += [f"{_num(idx[(a, b)]['center_error_tail_median']):.3g}" for a in alphas]
        share = min(_num(idx[(a, b)]["share_ok"]) for a in alphas)
        lines.append(f"| {b:.3g} | " + " | ".join(cells) + f" | {share:.2f} |")
    lines += ["", *boundary_lines(summary, bound, sampled)]
    shown = out.relative_to(ROOT) if out.is_relative_to(ROOT) else out
    lines += ["", f"Heat maps: `{shown}/heatmap_*.png` (not committed; re-made by "
              f"`python -m bench.run_all --sweep-only`).", ""]
    return "\n".join(lines)


def boundary_lines(summary: list[dict], bound: dict, sampled: float) -> list[str]:
    """Where the formation is reached on the grid, beside the gain condition's bounds."""
    W = [_num(s["W_tail_median"]) for s in summary]
    floor = min(w for w in W if math.isfinite(w))
    alphas = sorted({_num(s["alpha"]) for s in summary})
    parts = []
    for a in alphas:
        reach = sorted(_num(s["beta"]) for s in summary
                       if _num(s["alpha"]) == a and _num(s["W_tail_median"]) <= 1.1 * floor)
        below = [_num(s["beta"]) for s in summary if _num(s["alpha"]) == a
                 and _num(s["W_tail_median"]) > 1.1 * floor and (not reach or _num(s["beta"]) < reach[0])]
        parts.append(f"alpha = {a:g}: " + (f"from beta = {reach[0]:.3g}" if reach else "nowhere")
                     + (f" (not at beta = {', '.join(f'{b:.3g}' for b in below)})" if below else ""))
    betas = sorted({_num(s["beta"]) for s in summary})
    ce = {b: [_num(s["center_error_tail_median"]) for s in summary if _num(s["beta"]) == b]
          for b in betas}
    ce_lo = max(ce[betas[0]])
    ce_rest = min(min(v) for b, v in ce.items() if b != betas[0]) if len(betas) > 1 else math.nan
    conn = min(_num(s["share_connected"]) for s in summary)
    coll = min(_num(s["share_collision_free"]) for s in summary)
    first = [r for r in (_first_reach(summary, a, floor) for a in alphas) if r is not None]
    verdict = ("sufficient, not necessary: the formation is reached below it"
               if first and max(first) < sampled else "not contradicted by the runs")
    return [f"Formation reached (median tail W within 10% of its grid minimum "
            f"{floor:.3g}): {'; '.join(parts)}.",
            "",
            f"The gain condition of Theorem theoremswarm asks beta >= {sampled:.3g} along "
            f"these runs and beta >= {bound['certified']:.3g} certified over the theorem's "
            f"region; on this grid it is {verdict}.  Median tail centre error: at most "
            f"{ce_lo:.3g} at beta = {betas[0]:.3g}, at least {ce_rest:.3g} at every larger "
            f"beta of the grid (with explicit Euler the sign term moves the centre by up to "
            f"beta dt per step; not examined further here).  Smallest share of runs that "
            f"kept every initial edge: {conn:.2f}; without collision: {coll:.2f}."]


def _first_reach(summary, a, floor):
    reach = sorted(_num(s["beta"]) for s in summary
                   if _num(s["alpha"]) == a and _num(s["W_tail_median"]) <= 1.1 * floor)
    return reach[0] if reach else None


def _num(s) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def _section(text: str, title: str) -> str | None:
    """The section ``title`` of ``text`` (to the next "## " heading), or None."""
    k = text.find("\n" + title + "\n")
    if k < 0:
        return None
    end = text.find("\n## ", k + 1)
    return text[k + 1:end if end >= 0 else len(text)].rstrip() + "\n"


def _kept_section(title: str) -> str | None:
    return _section(RESULTS.read_text(), title) if RESULTS.exists() else None


def _kept_sweep_section() -> str | None:
    return _kept_section(SWEEP_SECTION)


def _replace_section(text: str, title: str, body: str) -> str:
    old = _section(text, title)
    if old is None:
        return text.rstrip() + "\n\n" + body.rstrip() + "\n"
    k = text.find("\n" + title + "\n") + 1
    return text[:k] + body.rstrip() + "\n" + text[k + len(old):]


def write_section(title: str, body: str) -> None:
    """Replace (or append) the section ``title`` of results.md by ``body``."""
    RESULTS.write_text(_replace_section(RESULTS.read_text(), title, body))


def run_scale_bench(quick: bool) -> str:
    """bench.sweep_scale in its own process; its results.md section."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep_scale.json"
        cmd = [sys.executable, "-c",
               "import json, sys; from bench import sweep_scale; "
               "json.dump(sweep_scale.run(sys.argv[2] == '1'), open(sys.argv[1], 'w'))",
               str(out), "1" if quick else "0"]
        print(f"[bench] sweep_scale{' (quick)' if quick else ''} ...", file=sys.stderr, flush=True)
        start = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT)
        wall = time.perf_counter() - start
        res = json.loads(out.read_text())
    from bench import sweep_scale
    t_end = "default t_end = 20" if res["t_end"] is None else f"t_end = {res['t_end']:g}"
    return "\n".join([
        SCALE_SECTION, "",
        f"`python -m bench.run_all --sweep-scale-only{' --quick' if quick else ''}` on "
        f"{datetime.now(timezone.utc):%Y-%m-%d}: the sweep `tvswarm sweep "
        f"examples/paper_single.toml --grid '{res['grid']}' --seeds {res['seeds']}` "
        f"({t_end}, dt = 0.001) in each configuration, one after the other, {wall:.0f} s in "
        f"all.  Runs/s = runs / Dask part (first submit to last result, including each "
        f"fresh worker's one-time compile of the shipped C and derivation).  The machine "
        f"may be shared: the median time per run (simulate + metrics, timed on the worker) "
        f"should be the same in every configuration, and where it grows, other jobs were "
        f"taking the cores and the ratios say more about them than about Dask.", "",
        sweep_scale.report(res), ""])


# ---------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fast pass (smaller sizes)")
    ap.add_argument("--only", default=",".join(BENCHES), metavar="NAMES",
                    help=f"comma-separated subset of {','.join(BENCHES)}")
    ap.add_argument("--sweep", action="store_true",
                    help="also run the 20 x 5 x 100 paper_single sweep (minutes)")
    ap.add_argument("--sweep-only", action="store_true",
                    help=f"only run the sweep and replace the sweep section of {RESULTS.name}")
    ap.add_argument("--sweep-out", default=str(ROOT / "out" / "sweep_paper_single"),
                    metavar="DIR")
    ap.add_argument("--sweep-scale", action="store_true",
                    help="also run bench.sweep_scale (runs/s: 1 and 2 local workers, an "
                         "external scheduler; minutes)")
    ap.add_argument("--sweep-scale-only", action="store_true",
                    help=f"only run bench.sweep_scale and replace its section of {RESULTS.name}")
    ap.add_argument("--no-write", action="store_true", help=f"do not write {RESULTS.name}")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--json-out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.child:
        res = child(args.child, args.quick)
        Path(args.json_out).write_text(json.dumps(res))
        return 0

    if args.sweep_only or args.sweep_scale_only:
        old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
        for flag, title, make in (
                (args.sweep_only, SWEEP_SECTION,
                 lambda: run_sweep_bench(Path(args.sweep_out).resolve())),
                (args.sweep_scale_only, SCALE_SECTION, lambda: run_scale_bench(args.quick))):
            if flag:
                md = make()
                print(md)
                old = _replace_section(old, title, md)
        if not args.no_write:
            RESULTS.write_text(old)
            print(f"\nwrote {RESULTS}", file=sys.stderr)
        return 0

    names = [n.strip() for n in args.only.split(",") if n.strip()]
    bad = [n for n in names if n not in BENCHES]
    if bad:
        ap.error(f"--only: unknown benchmark(s) {', '.join(bad)} (choose from {', '.join(BENCHES)})")
    load0 = os.getloadavg()
    start = time.perf_counter()
    results = [run_child(n, args.quick) for n in names]
    wall = time.perf_counter() - start
    load1 = os.getloadavg()
    table = one_table(results)
    miss = missed(results)
    print(table)
    print()
    print("\n".join(miss) if miss else "all aims met")
    for r in results:       # the footprint's own tables, as `tvswarm codegen --report` prints them
        if r["name"] == "footprint":
            from bench import footprint
            print()
            print(footprint.table(r["result"]))

    sweep_md = None
    if args.sweep:
        sweep_md = run_sweep_bench(Path(args.sweep_out).resolve())
        print()
        print(sweep_md)
    scale_md = None
    if args.sweep_scale:
        scale_md = run_scale_bench(args.quick)
        print()
        print(scale_md)
    if args.no_write:
        return 0
    if sweep_md is None:
        sweep_md = _kept_sweep_section()
    if scale_md is None:
        scale_md = _kept_section(SCALE_SECTION)
    cmd = "python -m bench.run_all" + (" --quick" if args.quick else "")
    md = ["# Benchmark results", "",
          f"Written by `{cmd}` (`make bench`) on {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC; "
          f"all benchmarks took {wall:.0f} s.  Every ratio compares two implementations "
          f"measured side by side in the same run on the same machine; absolute times "
          f"(compile seconds, memory) hold for this machine only.", "",
          "Machine:", "", *machine(),
          f"- load average (1 min) before / after: {load0[0]:.2f} / {load1[0]:.2f} "
          f"(the machine may be shared with other jobs)", "",
          "## All benchmarks", "", table, "", "## Aims missed", ""]
    md += [f"- {m}" for m in miss] if miss else ["- none"]
    md += ["", "## Details", "", details(results)]
    if sweep_md:
        md += ["", sweep_md.rstrip(), ""]
    if scale_md:
        md += ["", scale_md.rstrip(), ""]
    from bench.structure import SECTION as PHI_SECTION   # kept: `python -m bench.structure --write`
    phi_md = _kept_section(PHI_SECTION)
    if phi_md:
        md += ["", phi_md.rstrip(), ""]
    RESULTS.write_text("\n".join(md).rstrip() + "\n")
    print(f"\nwrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
