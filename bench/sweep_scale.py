"""Sweep scale benchmark: runs per second of the same gain sweep of
examples/paper_single.toml (default t_end, dt) on

* a local cluster of 1 worker process,
* a local cluster of 2 worker processes,
* an external scheduler (`dask scheduler` + 2 `dask worker` processes on 127.0.0.1, each
  with its own working directory and TMPDIR; the generated C travels with the tasks),
* the local cluster of 2 with ``--run-timeout`` (each batch in a forked child),

measured side by side in one process, one after the other.  Runs/s is the number of
runs over the Dask part of :func:`verify.sweep.run_sweep` (first submit to last result),
which includes each worker's one-time set-up (compiling the shipped C, deriving the
terms): every configuration starts with fresh workers and an empty build cache.

    python -m bench.sweep_scale [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SPEC = ROOT / "examples" / "paper_single.toml"
GRID = "beta=5:20:4"
SEEDS, QUICK_SEEDS = 25, 8
QUICK_T_END = 5.0
CONFIGS = ("local1", "local2", "external2", "local2_timeout")
LABELS = {"local1": "local cluster, 1 worker process",
          "local2": "local cluster, 2 worker processes",
          "external2": "external scheduler (dask scheduler + 2 dask worker processes)",
          "local2_timeout": "local cluster, 2 worker processes, --run-timeout 600"}


def _one(config: str, root: Path, seeds: int, t_end) -> dict:
    from verify.sweep import parse_grid, run_sweep
    from verify.sweep.processes import DaskProcesses
    out = root / config / "out"
    cache = root / config / "cache"
    old = os.environ.get("TVSWARM_SWEEP_CACHE")
    os.environ["TVSWARM_SWEEP_CACHE"] = str(cache)      # local workers: an empty cache
    load0 = os.getloadavg()[0]
    kw = dict(seeds=seeds, t_end=t_end, plots=False, progress=False)
    try:
        if config == "external2":
            with DaskProcesses(root / config / "cluster",
                               env={"TVSWARM_SWEEP_CACHE": None}) as dp:  # own TMPDIRs
                dp.add_worker("w1")
                dp.add_worker("w2")
                dp.wait_for_workers(2)
                res = run_sweep(SPEC, parse_grid(GRID), out, scheduler=dp.address, **kw)
        else:
            res = run_sweep(SPEC, parse_grid(GRID), out, n_workers=1 if config == "local1" else 2,
                            run_timeout=600 if config.endswith("timeout") else None, **kw)
    finally:
        if old is None:
            os.environ.pop("TVSWARM_SWEEP_CACHE", None)
        else:
            os.environ["TVSWARM_SWEEP_CACHE"] = old
    ok = sum(r["status"] == "ok" for r in res.rows)
    per_run = sorted(float(r["run_seconds"]) for r in res.rows)
    return {"config": config, "runs": res.executed, "ok": ok, "workers": res.workers,
            "dask_s": res.run_wall_seconds, "wall_s": res.wall_seconds,
            "runs_per_s": res.executed / res.run_wall_seconds,
            "median_run_s": per_run[len(per_run) // 2], "load_before": load0,
            "load_after": os.getloadavg()[0]}


def run(quick: bool = False) -> dict:
    seeds = QUICK_SEEDS if quick else SEEDS
    t_end = QUICK_T_END if quick else None
    rows = []
    with tempfile.TemporaryDirectory(prefix="tvswarm-bench-sweep-") as tmp:
        for c in CONFIGS:
            print(f"  sweep_scale: {LABELS[c]} ...", file=sys.stderr, flush=True)
            rows.append(_one(c, Path(tmp), seeds, t_end))
    by = {r["config"]: r for r in rows}
    rate = {c: by[c]["runs_per_s"] for c in CONFIGS}
    return {"grid": GRID, "seeds": seeds, "t_end": t_end, "quick": quick, "rows": rows,
            "ratios": {"local2 / local1": rate["local2"] / rate["local1"],
                       "external2 / local2": rate["external2"] / rate["local2"],
                       "external2 / local1": rate["external2"] / rate["local1"],
                       "local2 --run-timeout / local2": rate["local2_timeout"] / rate["local2"]}}


def report(res: dict) -> str:
    lines = ["| configuration | runs (ok) | Dask part | runs/s | median per run | "
             "load avg before / after |", "|---|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {LABELS[r['config']]} | {r['runs']} ({r['ok']}) | {r['dask_s']:.1f} s | "
                     f"{r['runs_per_s']:.2f} | {r['median_run_s'] * 1e3:.0f} ms | "
                     f"{r['load_before']:.2f} / {r['load_after']:.2f} |")
    lines += ["", "| ratio of runs/s (same run, side by side) | value |", "|---|---|"]
    lines += [f"| {k} | {v:.2f}x |" for k, v in res["ratios"].items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    print(report(run(args.quick)))
    return 0


if __name__ == "__main__":
    t0 = time.perf_counter()
    rc = main()
    print(f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    sys.exit(rc)
