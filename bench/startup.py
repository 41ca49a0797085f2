"""Start-up benchmark (issue 28 item 5), whole processes side by side in one run:

* ``tvswarm --help`` against a bare ``python -c pass`` (the interpreter's own start);
* ``python -c "import verify.cli"``;
* whole-process ``tvswarm codegen`` of the 2-D dense spec :func:`bench.specs.dense` (m = 2,
  double integrator, 3 agents, sympy backend) against the plain CasADi script doing the
  same job (``python -m bench.casadi_plain 2``: φ_i, ∇f, H and S_i into one C file with
  ``ca.CodeGenerator``), each the best of REPEATS runs, alternately.

    python -m bench.startup [--write]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

from bench import specs

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## Start-up (issue 28 item 5)"
REPEATS = 5
AIMS = {"help": 0.3, "codegen": 2.5}


def _wall(cmd: list[str], cwd: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def run() -> dict:
    py = sys.executable
    with tempfile.TemporaryDirectory(prefix="tvswarm-bench-startup-") as tmp:
        tmp = Path(tmp)
        spec = tmp / "dense2.toml"
        spec.write_text(specs.dense(2))
        cmds = {
            "python": [py, "-c", "pass"],
            "help": [py, "-m", "verify.cli", "--help"],
            "import": [py, "-c", "import verify.cli"],
            "codegen": [py, "-m", "verify.cli", "codegen", str(spec), "-o",
                        str(tmp / "gen"), "--force"],
            "casadi": [py, "-m", "bench.casadi_plain", "2", "--out", str(tmp / "plain")],
        }
        load0 = os.getloadavg()[0]
        best = {k: float("inf") for k in cmds}
        for _ in range(REPEATS):
            for k, cmd in cmds.items():
                best[k] = min(best[k], _wall(cmd, ROOT))
        return {"best_s": best, "load_before": load0, "load_after": os.getloadavg()[0],
                "codegen_ratio": best["codegen"] / best["casadi"]}


def report(r: dict) -> str:
    b = r["best_s"]
    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    ok = lambda v, aim: "yes" if v <= aim else "**MISSED**"
    return "\n".join([
        SECTION, "",
        f"`python -m bench.startup` on {now}; whole processes, best of {REPEATS} alternate "
        f"runs each; load average (1 min) before / after: {r['load_before']:.2f} / "
        f"{r['load_after']:.2f}.", "",
        "| measure | value | peer | aim | met |", "|---|---|---|---|---|",
        f"| `tvswarm --help` | {b['help']:.3f} s | `python -c pass` {b['python']:.3f} s | "
        f"<= {AIMS['help']} s | {ok(b['help'], AIMS['help'])} |",
        f"| `python -c \"import verify.cli\"` | {b['import']:.3f} s | `python -c pass` "
        f"{b['python']:.3f} s | (no SymPy: tests/test_cli_startup.py) | |",
        f"| whole-process `tvswarm codegen` dense m = 2 / plain CasADi script | "
        f"{r['codegen_ratio']:.2f}x ({b['codegen']:.2f} s vs {b['casadi']:.2f} s) | "
        f"`python -m bench.casadi_plain 2` | <= {AIMS['codegen']}x | "
        f"{ok(r['codegen_ratio'], AIMS['codegen'])} |", ""])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true",
                    help=f"replace the '{SECTION}' section of bench/results.md")
    a = ap.parse_args(argv)
    md = report(run())
    print(md)
    if a.write:
        from bench.run_all import write_section
        write_section(SECTION, md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
