"""Sweep figures: per summary metric a heat map over the grid (a curve for a 1-D grid;
a third axis gives one figure per value) with the certified β bound of the gain
condition drawn as a line and the β required along the simulated runs dashed.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .grid import Axis


#: (column, title, kind) of each figure; kind: share | log | lin
FIGURES = (
    ("share_ok", "share of runs with status ok", "share"),
    ("share_connected", "share of runs that kept every initial edge", "share"),
    ("share_collision_free", "share of runs without collision", "share"),
    ("center_error_tail_median", "median tail max centre error |x_bar - x*|", "log"),
    ("center_error_tail_max", "max tail max centre error |x_bar - x*|", "log"),
    ("W_tail_median", "median tail max of W (potential: formation)", "log"),
    ("W1_tail_median", "median tail max of W1 (tracking: 1/2|sum grad f_j|^2)", "log"),
    ("min_distance_min", "min distance over runs", "lin"),
    ("switch_rate_median", "median sign switches per unit time", "log"),
    ("velocity_error_tail_median", "median tail max velocity error max_i |v_i - v*|", "log"),
)


def _edges(vals: np.ndarray) -> np.ndarray:
    if vals.size == 1:
        h = 0.5 * max(abs(vals[0]), 1.0)
        return np.array([vals[0] - h, vals[0] + h])
    mid = 0.5 * (vals[1:] + vals[:-1])
    return np.concatenate([[2 * vals[0] - mid[0]], mid, [2 * vals[-1] - mid[-1]]])


#: below this relative range (max − min) / max(|max|, |min|) a heat map's values are one
#: value up to round-off, and the colour scale is drawn flat instead of stretched over it
FLAT_RANGE = 1e-9
#: at most this many ticks per axis, each at a grid value
MAX_TICKS = 12


def flat_value(Z: np.ndarray) -> float | None:
    """The one value of ``Z``'s finite entries when their relative range is below
    :data:`FLAT_RANGE` (round-off around one number), else None."""
    v = Z[np.isfinite(Z)]
    if not v.size:
        return None
    lo, hi = float(v.min()), float(v.max())
    scale = max(abs(lo), abs(hi))
    return 0.5 * (lo + hi) if hi - lo <= FLAT_RANGE * scale else None


def grid_ticks(vals) -> np.ndarray:
    """Tick positions on the grid values themselves (every k-th for a long axis, the
    last one always), never on the cell edges."""
    vals = np.asarray(vals, float)
    k = max(1, math.ceil(vals.size / MAX_TICKS))
    keep = list(range(0, vals.size, k))
    if keep[-1] != vals.size - 1:
        keep[-1] = vals.size - 1
    return vals[keep]


def _sampled_required(summary, dynamics) -> float:
    key = "required_beta_sampled"      # the gain condition of the spec's dynamics (summary)
    v = np.array([s[key] for s in summary], float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def plot_sweep(out: Path, axes: Sequence[Axis], summary: Sequence[dict], bounds: dict,
               problem) -> list[Path]:
    """Heat maps (2-D grid; a third axis: one figure per value) or curves (1-D grid) of
    each summary metric, with the certified β bound as a line where β is an axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    names = [a.name for a in axes]
    order = (["beta"] if "beta" in names else []) + [n for n in names if n != "beta"]
    ax_of = {a.name: a for a in axes}
    xname = order[0]
    yname = order[1] if len(order) > 1 else None
    facet = order[2] if len(order) > 2 else None
    figs: list[Path] = []
    sampled = _sampled_required(summary, problem.dynamics)
    index = {(s["alpha"], s["beta"], s["tau"]): s for s in summary}

    def lookup(vals: dict):
        p = {"alpha": float(problem.gains.alpha), "beta": float(problem.gains.beta),
             "tau": None if problem.gains.tau is None else float(problem.gains.tau)}
        p.update(vals)
        return index.get((p["alpha"], p["beta"], p["tau"]))

    def bound_at(tau):
        b = bounds.get(tau)
        if b is None and len(bounds) == 1:
            b = next(iter(bounds.values()))
        return b or {}

    def draw_beta_lines(ax, xs, ys_tau=None, spec_tau=None, vertical=True):
        xmax = max(ax_of["beta"].values)
        handles = []
        if ys_tau is not None:     # y axis is tau: bound per tau as a polyline
            cert = [bound_at(t).get("certified") for t in ys_tau]
            if all(c is not None for c in cert):
                handles += ax.plot(cert, ys_tau, "r-", lw=2, label="certified beta bound")
            return handles, [c for c in cert if c is not None]
        b = bound_at(spec_tau)
        shown, off = [], 0
        cert_label = "certified beta bound" + (" (path-graph λ₂)" if b.get("lambda2") else "")
        for key, style, label in (("certified", "r-", cert_label),
                                  ("weaker", "r:", "certified |phi|_inf bound")):
            v = b.get(key)
            if v is None or not math.isfinite(v):
                continue
            shown.append(v)
            if v <= 2 * xmax:
                handles.append(ax.axvline(v, color="r", ls=style[1:], lw=2, label=f"{label} {v:.3g}"))
            else:
                ax.annotate(f"{label} {v:.3g} (off the chart) ->", xy=(0.99, 0.03 + 0.06 * off),
                            xycoords="axes fraction", ha="right", fontsize=8, color="r",
                            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8})
                off += 1
        if math.isfinite(sampled):
            handles.append(ax.axvline(sampled, color="k", ls="--", lw=1.5,
                                      label=f"required beta along the runs {sampled:.3g}"))
        return handles, shown

    facets = [None] if facet is None else list(ax_of[facet].values)
    for col, title, kind in FIGURES:
        vals_all = np.array([s[col] for s in summary], float)
        if not np.isfinite(vals_all).any():
            continue
        for fv in facets:
            fixed = {} if fv is None else {facet: fv}
            suffix = "" if fv is None else f"_{facet}={fv:g}"
            fig, ax = plt.subplots(figsize=(7.5, 5.0))
            xs = np.array(ax_of[xname].values)
            tau_here = fixed.get("tau", problem.gains.tau)
            if yname is None:
                ys = np.array([(lookup({xname: x}) or {}).get(col, math.nan) for x in xs], float)
                ax.plot(xs, ys, "o-", label=col)
                ax.set_xticks(grid_ticks(xs))
                ax.set_xlabel(xname)
                ax.set_ylabel(col)
                if kind == "log" and np.nanmin(np.where(ys > 0, ys, np.nan)) > 0 \
                        and np.all(ys[np.isfinite(ys)] > 0):
                    ax.set_yscale("log")
                if kind == "share":
                    ax.set_ylim(-0.05, 1.05)
                if xname == "beta":
                    draw_beta_lines(ax, xs, spec_tau=tau_here)
                ax.legend(fontsize=8, loc="best")
                name = f"curve_{col}{suffix}.png"
            else:
                ys_ax = np.array(ax_of[yname].values)
                Z = np.full((ys_ax.size, xs.size), np.nan)
                for i, y in enumerate(ys_ax):
                    for j, x in enumerate(xs):
                        s = lookup({xname: x, yname: y, **fixed})
                        if s is not None:
                            Z[i, j] = s[col]
                norm = None
                pos = Z[np.isfinite(Z) & (Z > 0)]
                flat = flat_value(Z) if kind != "share" else None
                if kind == "log" and flat is None and pos.size \
                        and np.all(Z[np.isfinite(Z)] > 0) and pos.max() > 10 * pos.min():
                    norm = LogNorm(vmin=pos.min(), vmax=pos.max())
                kw = {"vmin": 0.0, "vmax": 1.0, "cmap": "RdYlGn"} if kind == "share" else \
                     {"cmap": "viridis", "norm": norm}
                label = col
                if flat is not None:         # one value: a flat scale, not its round-off
                    pad = abs(flat) or 1.0
                    kw = {"cmap": "viridis", "vmin": flat - pad, "vmax": flat + pad}
                    label = f"{col} (the same at every point: {flat:.6g})"
                mesh = ax.pcolormesh(_edges(xs), _edges(ys_ax), np.ma.masked_invalid(Z),
                                     shading="flat", **kw)
                fig.colorbar(mesh, ax=ax, label=label)
                ax.set_xticks(grid_ticks(xs))
                ax.set_yticks(grid_ticks(ys_ax))
                ax.set_xlabel(xname)
                ax.set_ylabel(yname)
                if xname == "beta":
                    handles, shown = draw_beta_lines(
                        ax, xs, ys_tau=ys_ax if yname == "tau" else None, spec_tau=tau_here)
                    lo, hi = _edges(xs)[[0, -1]]
                    extra = [v for v in shown if hi < v <= 2 * xs.max()]
                    if extra:
                        ax.set_xlim(lo, max(extra) * 1.04)
                    if handles:
                        ax.legend(fontsize=8, loc="upper right", framealpha=0.85)
                name = f"heatmap_{col}{suffix}.png"
            b = bound_at(tau_here)
            sub = f"{problem.name}, {len(summary)} grid points"
            if xname != "beta" and b.get("certified") is not None:
                sub += f"; certified beta bound {b['certified']:.3g} (spec beta {problem.gains.beta:g})"
            ax.set_title(f"{title}{'' if fv is None else f' ({facet} = {fv:g})'}\n{sub}", fontsize=9)
            fig.tight_layout()
            path = out / name
            fig.savefig(path, dpi=110)
            plt.close(fig)
            figs.append(path)
    return figs
