"""The estimator laws' targets (symbolic.law.estimator), measured against the paper's
laws as peers in one run: each law on examples/logcosh_estimator.toml (non-identical,
state- and time-dependent Hessians), the C harness at the spec's dt = 1e-4, t_end = 20.

    python -m bench.estimator            # prints the table
    python -m bench.estimator --write    # and records it in bench/results.md

Per law: the centre error ‖x̄ − x*‖ and max_i ‖x_i − x*‖ over the last 25 % of the run,
edges lost, the minimum distance, sign switches per second and the sampled estimator
gain requirement (estimator laws).  No timing is asserted anywhere."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import tempfile
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "examples" / "logcosh_estimator.toml"
#: (label, blocks, epsilon): the paper's laws as peers, then the estimator laws
LAWS = (("paper", (), None), ("pairwise", ("pairwise",), None),
        ("extension", ("extension",), None), ("estimator", ("estimator",), None),
        ("estimator-consensus", ("estimator-consensus",), None),
        ("estimator+boundary-tanh (eps 0.01)", ("estimator", "boundary-tanh"), 0.01))
#: the same spec on a double integrator (no tau): (label, blocks)
DOUBLE_LAWS = (("paper (double)", ()), ("estimator-consensus (double)", ("estimator-consensus",)))
SECTION = "## Estimator laws"


def measure() -> list[dict]:
    import numpy as np

    from symbolic.law import make_law
    from symbolic.spec import load_spec
    from verify.sim.pipeline import run_spec
    from symbolic.spec import parse_spec
    base = load_spec(SPEC)
    text = SPEC.read_text().split("\n[law]")[0]
    double = parse_spec(text.replace('dynamics = "single"', 'dynamics = "double"')
                        .replace("tau = 1.0\n", ""))
    cases = [(label, dataclasses.replace(base, law=make_law(list(blocks), epsilon=eps)))
             for label, blocks, eps in LAWS]
    cases += [(label, dataclasses.replace(double, law=make_law(list(blocks), dynamics="double")))
              for label, blocks in DOUBLE_LAWS]
    rows = []
    with tempfile.TemporaryDirectory(prefix="tvswarm-bench-est-") as tmp:
        for label, p in cases:
            r = run_spec(p, Path(tmp) / label.replace(" ", "_"), label=label,
                         log=lambda *_: None,
                         write_files=False, checks=False)
            m = r.metrics.values
            tr, xs = r.trajectory, r.optimal.x
            tail = tr.t >= tr.t[0] + 0.75 * (tr.t[-1] - tr.t[0])
            agent_err = float(np.nanmax(np.linalg.norm(tr.x[tail] - xs[tail][:, None, :],
                                                       axis=2)))
            rows.append({"law": label, "status": m["status"],
                         "centre": m["center_error_tail_max"], "agents": agent_err,
                         "edges_lost": m["edges_lost"], "min_distance": m["min_distance"],
                         "switches": m["sign_switches_per_second"],
                         "beta_needed": m.get("estimator_beta_required", math.nan)})
    return rows


def table(rows: list[dict]) -> str:
    f = (lambda v: "—" if v is None or (isinstance(v, float) and math.isnan(v)) else
         f"{v:.3g}" if isinstance(v, float) else str(v))
    head = ("| law | status | ‖x̄ − x*‖ tail max | max_i ‖x_i − x*‖ tail max | edges lost | "
            "min distance | sign switches/s | estimator β needed (sampled) |\n"
            "|---|---|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(
        f"| {r['law']} | {r['status']} | {f(r['centre'])} | {f(r['agents'])} | "
        f"{r['edges_lost']} | {f(r['min_distance'])} | {f(r['switches'])} | "
        f"{f(r['beta_needed'])} |" for r in rows)


def write_section(md: str) -> None:
    path = ROOT / "bench" / "results.md"
    text = path.read_text() if path.exists() else "# Benchmark results\n"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    stamp = f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M}"
    body = (f"{SECTION}\n\n`python -m bench.estimator` on {stamp} UTC (load {load:.1f}): "
            "examples/logcosh_estimator.toml (5 agents, 2-D, "
            "non-identical Hessians depending on x and t), every law from the same start, "
            "the C harness at dt = 1e-4 to t_end = 20; the paper's laws are the peers (the "
            "double rows: the same costs on a double integrator).\n\n"
            + md + "\n")
    k = text.find("\n" + SECTION)
    if k >= 0:
        end = text.find("\n## ", k + 1)
        text = text[:k + 1] + body + ("" if end < 0 else "\n" + text[end + 1:])
    else:
        text = text.rstrip() + "\n\n" + body
    path.write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.estimator", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="record the table in bench/results.md")
    args = ap.parse_args(argv)
    md = table(measure())
    print(md)
    if args.write:
        write_section(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
