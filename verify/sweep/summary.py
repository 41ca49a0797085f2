"""Per grid point statistics over the seeds (:func:`summarize`) and ``DIR/summary.csv``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from .grid import Axis
from .store import NOT_SIMULATED, _float, _fmt, row_key, run_key


def summarize(rows: Sequence[dict], axes: Sequence[Axis], points: Sequence[dict],
              dynamics: str = "single") -> list[dict]:
    """One row per grid point.  ``required_beta_sampled`` is the β the theorem's gain
    condition required along the runs (max over the seeds): max_i ‖φ_i‖₁ for the single
    integrator (Theorem theoremswarm), the gain ratio ‖(Π⊗I)Φ‖₂/√λ₂ for the double
    (Theorem theoremswarmdouble)."""
    required_col = "max_phi_l1_max" if dynamics == "single" else "gain_ratio_max"
    groups: dict = {}
    for r in rows:
        groups.setdefault(row_key(r)[:3], []).append(r)
    out = []
    for p in points:
        rs = groups.get(run_key(p["alpha"], p["beta"], p["tau"], 0)[:3], [])
        sims = [r for r in rs if r["status"] not in NOT_SIMULATED]

        def col(name, rr=rs):
            v = np.array([_float(r[name]) for r in rr], float)
            return v[np.isfinite(v)]

        def stat(fn, name):
            v = col(name)
            return float(fn(v)) if v.size else math.nan

        s = {"alpha": p["alpha"], "beta": p["beta"], "tau": p["tau"], "runs": len(rs),
             "errors": len(rs) - len(sims),
             "share_ok": (sum(r["status"] == "ok" for r in rs) / len(rs)) if rs else math.nan,
             "share_connected": (sum(r["status"] != "edge_lost" and _float(r["edges_lost"]) == 0
                                     for r in sims) / len(sims)) if sims else math.nan,
             "share_collision_free": (sum(r["status"] != "collision" for r in sims) / len(sims))
             if sims else math.nan,
             "center_error_tail_median": stat(np.median, "center_error_tail_max"),
             "center_error_tail_max": stat(np.max, "center_error_tail_max"),
             "W_tail_median": stat(np.median, "W_tail_max"),
             "W1_tail_median": stat(np.median, "W1_tail_max"),
             "min_distance_min": stat(np.min, "min_distance"),
             "switch_rate_median": stat(np.median, "sign_switch_rate_mean"),
             "velocity_error_tail_median": stat(np.median, "velocity_error_tail_max"),
             "required_beta_sampled": stat(np.max, required_col),
             "max_phi_l1_max": stat(np.max, "max_phi_l1_max"),
             "gain_ratio_max": stat(np.max, "gain_ratio_max"),
             "run_seconds_median": stat(np.median, "run_seconds")}
        out.append(s)
    return out


def _write_summary(path: Path, summary: Sequence[dict], axes) -> None:
    if not summary:
        return
    cols = list(summary[0])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for s in summary:
        w.writerow([_fmt(s[c]) for c in cols])
    tmp = path.with_suffix(".tmp")
    tmp.write_text(buf.getvalue())
    os.replace(tmp, path)
