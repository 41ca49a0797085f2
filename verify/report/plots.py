"""PNG figures of one run (matplotlib, Agg backend; nothing is shown on screen)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from functools import lru_cache

import numpy as np

from verify.sim.pipeline import RunResult
from verify.sim.trajectory import Trajectory
from verify.sim.xstar import OptimalTrajectory


@lru_cache(maxsize=None)
def pyplot():
    """matplotlib.pyplot on the Agg backend, imported on first use (it costs about a
    second, which ``tvswarm --help`` and commands that draw nothing should not pay)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt

DPI = 110


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    pyplot().close(fig)
    return path


MAX_PAIRS = 6          # coordinate-pair panels drawn for m >= 3
LEGEND_AGENTS = 10     # agents named in a legend


#: the trajectory figures draw at most about this many agent positions (records x agents)
PLOT_POINTS = 1_000_000


def _drawn_records(traj: Trajectory, notes: list) -> tuple[np.ndarray, np.ndarray]:
    """(t, x) at the records the trajectory figures draw: every record up to PLOT_POINTS
    positions, else every k-th (and the last), which ``notes`` says."""
    K, N, _ = traj.x.shape
    stride = -(-K * N // PLOT_POINTS)
    if stride <= 1:
        return traj.t, traj.x
    notes.append(f"trajectories drawn at 1 record in {stride} ({K} records x {N} agents "
                 f"> {PLOT_POINTS} points)")
    rows = np.unique(np.r_[np.arange(0, K, stride), K - 1])
    return traj.t[rows], traj.x[rows]


def _pair_panel(ax, x: np.ndarray, opt: OptimalTrajectory, a: int, b: int, names, colors):
    N = x.shape[1]
    if N <= LEGEND_AGENTS:
        for k in range(N):
            ax.plot(x[:, k, a], x[:, k, b], lw=0.8, color=colors[k],
                    label=f"agent {k + 1}")
            ax.plot(x[0, k, a], x[0, k, b], "o", ms=3, color=colors[k])
            ax.plot(x[-1, k, a], x[-1, k, b], "s", ms=4, color=colors[k])
    else:
        # one artist per kind, not three per agent: matplotlib's cost is per artist
        from matplotlib.collections import LineCollection
        paths = np.stack([x[:, :, a].T, x[:, :, b].T], axis=-1)   # (N, K, 2)
        ax.add_collection(LineCollection(paths, lw=0.8, colors=colors))
        ax.scatter(x[0, :, a], x[0, :, b], s=9, c=colors, marker="o")
        ax.scatter(x[-1, :, a], x[-1, :, b], s=16, c=colors, marker="s")
        ax.autoscale_view()
    c = x.mean(axis=1)
    ax.plot(c[:, a], c[:, b], "k--", lw=1.2, label="centre of the agents")
    ax.plot(opt.x[:, a], opt.x[:, b], color="0.5", lw=2.5, alpha=0.5, label="optimal x*(t)")
    ax.set_xlabel(names[a])
    ax.set_ylabel(names[b])
    ax.set_aspect("equal", adjustable="datalim")


def _legend_loc(N: int) -> str:
    """"best" places the legend by testing every drawn vertex: for a crowd, a fixed corner."""
    return "best" if N <= LEGEND_AGENTS else "upper right"


def _names(m: int, state) -> list[str]:
    return list(state) if state is not None and len(state) == m else \
        [f"coordinate {k + 1}" for k in range(m)]


def plot_trajectories(traj: Trajectory, opt: OptimalTrajectory, title: str, path: Path,
                      state=None, notes: list | None = None) -> Path:
    """Agents' trajectories with the optimal trajectory x*(t) (the paper's Figs.
    sgldisfig / dblswarmfig): coordinate 1 against t for m = 1, the plane for m = 2, and
    for m >= 3 one panel per coordinate pair (at most MAX_PAIRS; the rest is listed in
    ``notes``)."""
    import itertools
    plt = pyplot()
    K, N, m = traj.x.shape
    names = _names(m, state)
    notes = notes if notes is not None else []
    colors = plt.cm.tab10(np.arange(N) % 10)
    if N > LEGEND_AGENTS:
        notes.append(f"agent legend (N = {N} > {LEGEND_AGENTS}; colours repeat every 10 agents)")
    t, x = _drawn_records(traj, notes)
    if m >= 3:
        pairs = list(itertools.combinations(range(m), 2))
        if len(pairs) > MAX_PAIRS:
            notes.append(f"trajectory panels of {len(pairs) - MAX_PAIRS} coordinate pairs "
                         f"beyond the first {MAX_PAIRS} (m = {m})")
            pairs = pairs[:MAX_PAIRS]
        cols = min(3, len(pairs))
        rows = -(-len(pairs) // cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
        for ax, (a, b) in zip(axes.flat, pairs):
            _pair_panel(ax, x, opt, a, b, names, colors)
        for ax in list(axes.flat)[len(pairs):]:
            ax.set_visible(False)
        axes.flat[0].legend(fontsize=6, loc=_legend_loc(N))
        fig.suptitle(title)
        return _save(fig, path)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    if m == 2:
        _pair_panel(ax, x, opt, 0, 1, names, colors)
    else:
        from matplotlib.collections import LineCollection
        paths = np.stack([np.broadcast_to(t, (N, len(t))), x[:, :, 0].T], axis=-1)
        ax.add_collection(LineCollection(paths, lw=0.8, colors=colors))
        ax.autoscale_view()
        ax.plot(opt.t, opt.x[:, 0], color="0.5", lw=2.5, alpha=0.5, label="optimal x*(t)")
        ax.set_xlabel("t")
        ax.set_ylabel(names[0])
    ax.set_title(title)
    ax.legend(fontsize=7, loc=_legend_loc(N))
    return _save(fig, path)


def plot_trajectories_3d(traj: Trajectory, opt: OptimalTrajectory, title: str, path: Path,
                         state=None, notes: list | None = None) -> Path:
    """A 3-D view of coordinates 1-3 (m >= 3; for m > 3 the rest is listed in ``notes``)."""
    plt = pyplot()
    K, N, m = traj.x.shape
    names = _names(m, state)
    if m > 3 and notes is not None:
        notes.append(f"3-D view shows {', '.join(names[:3])} only (m = {m})")
    colors = plt.cm.tab10(np.arange(N) % 10)
    fig = plt.figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(projection="3d")
    if N <= LEGEND_AGENTS:
        for k in range(N):
            ax.plot(traj.x[:, k, 0], traj.x[:, k, 1], traj.x[:, k, 2], lw=0.8,
                    color=colors[k], label=f"agent {k + 1}")
    else:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection
        _, x = _drawn_records(traj, [])      # plot_trajectories notes the stride
        ax.add_collection3d(Line3DCollection(np.swapaxes(x[:, :, :3], 0, 1), lw=0.8,
                                             colors=colors))
        ax.auto_scale_xyz(x[..., 0], x[..., 1], x[..., 2])
    ax.scatter(*traj.x[-1, :, :3].T, s=10, c=colors, marker="s")
    c = traj.center()
    ax.plot(c[:, 0], c[:, 1], c[:, 2], "k--", lw=1.2, label="centre of the agents")
    ax.plot(opt.x[:, 0], opt.x[:, 1], opt.x[:, 2], color="0.5", lw=2.5, alpha=0.5,
            label="optimal x*(t)")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_zlabel(names[2])
    ax.set_title(title)
    ax.legend(fontsize=6, loc=_legend_loc(N))
    return _save(fig, path)


def plot_series(t, series: dict, title: str, ylabel: str, path: Path, *, log=False,
                hlines: dict | None = None, notes: list | None = None,
                vlines: dict | None = None, marker: str | None = None) -> Path:
    """Series against t (``hlines`` {label: (y, style)}, ``vlines`` {label: t}; ``marker``:
    also a marker at each point).  On a
    log scale, values <= 0 cannot be drawn: how many records were left out is appended to
    ``notes``."""
    fig, ax = pyplot().subplots(figsize=(6.4, 3.6))
    for label, y in series.items():
        y = np.asarray(y, float)
        if log:
            hidden = int(np.sum(np.isfinite(y) & (y <= 0)))
            if hidden and notes is not None:
                notes.append(f"{path.stem}: {label} <= 0 at {hidden} of {y.size} records "
                             f"(not shown on the log scale)")
            y = np.where(y > 0, y, np.nan)
        ax.plot(t, y, lw=1.0, label=label, marker=marker, ms=3)
    for label, (value, style) in (hlines or {}).items():
        ax.axhline(value, ls=style, color="k", lw=0.9, label=label)
    for label, value in (vlines or {}).items():
        ax.axvline(value, ls=":", color="r", lw=0.9, label=label)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_run(traj: Trajectory, opt: OptimalTrajectory, metrics: dict, out: Path, label: str,
             collision_tol: float, state=None, notes: list | None = None) -> dict[str, Path]:
    """All figures of one run; returns {name: path}.  What the figures leave out (and
    why) is appended to ``notes``."""
    out.mkdir(parents=True, exist_ok=True)
    notes = notes if notes is not None else []
    t = traj.t
    bad = int(np.sum(~np.all(np.isfinite(traj.x.reshape(len(t), -1)), axis=1)))
    if bad:
        notes.append(f"{bad} record(s) with non-finite positions (the failure record)")
    figs = {"trajectories": plot_trajectories(traj, opt, f"{label}: trajectories",
                                              out / "trajectories.png", state, notes)}
    if traj.x.shape[2] >= 3:
        figs["trajectories_3d"] = plot_trajectories_3d(traj, opt, f"{label}: trajectories (3-D)",
                                                       out / "trajectories_3d.png", state, notes)
    errs = {"‖mean x_i − x*‖": metrics["center_error"]}
    if "velocity_error" in metrics:
        errs["‖mean v_i − v*‖"] = metrics["velocity_error"]
        errs["max_i ‖v_i − v*‖"] = metrics["velocity_spread"]
    figs["center_error"] = plot_series(t, errs, f"{label}: tracking error", "error",
                                       out / "center_error.png", log=True, notes=notes)
    figs["min_distance"] = plot_series(
        t, {"min distance": traj.min_distance}, f"{label}: minimum inter-agent distance",
        "distance", out / "min_distance.png",
        hlines={"0": (0.0, "-"), f"collision tolerance {collision_tol:.2g}": (collision_tol, ":"),
                (f"d = {metrics['d']:g}" if metrics.get("spacing_uniform", True) else
                 f"smallest d_ij = {metrics['d']:g}"): (metrics["d"], "--")})
    if "formation_error_mean" in metrics:
        fz = metrics.get("formation_frozen_at")
        figs["formation"] = plot_series(
            t, {"mean |r_ij − d_ij| (initial pairs)": metrics["formation_error_mean"],
                "max |r_ij − d_ij|": metrics["formation_error"]},
            f"{label}: distance to d_ij — {metrics['formation_verdict']}", "|r_ij − d_ij|",
            out / "formation.png",
            hlines={f"tolerance {metrics['formation_tol']:.3g}": (metrics["formation_tol"], "--")},
            vlines=None if fz is None else {f"froze, t ≈ {fz:.3g}": fz})
    lam = np.asarray(metrics["lambda2"], float)
    sampled = metrics.get("lambda2_records", len(t)) < len(t)   # metrics.lambda2_method
    keep = np.isfinite(lam) if sampled else slice(None)
    figs["lambda2"] = plot_series(
        t[keep], {"λ₂(L(t))" + (" at sampled records" if sampled else ""): lam[keep]},
        f"{label}: algebraic connectivity", "λ₂", out / "lambda2.png",
        hlines={"0": (0.0, "-")}, marker="o" if sampled else None)
    beta = metrics["beta"]
    if metrics["dynamics"] == "single":
        figs["beta_condition"] = plot_series(
            t, {"max_i ‖φ_i‖₁": metrics["max_phi_l1_series"]},
            f"{label}: gain condition of Theorem theoremswarm", "value",
            out / "beta_condition.png", hlines={f"β = {beta:g}": (beta, "--")})
    else:
        figs["beta_condition"] = plot_series(
            t[keep], {"‖(Π⊗I)Φ‖₂ / √λ₂" + (" at sampled records" if sampled else ""):
                      np.asarray(metrics["gain_ratio"], float)[keep]},
            f"{label}: gain condition of Theorem theoremswarmdouble", "value",
            out / "beta_condition.png", hlines={f"β = {beta:g}": (beta, "--")},
            marker="o" if sampled else None)
    w1 = ("W1 (corrected S_i = −H⁻¹(∂∇f_i/∂t + ∇f_i))" if metrics["dynamics"] == "double"
          else "W1")
    figs["lyapunov"] = plot_series(t, {"W": traj.W, w1: traj.W1}, f"{label}: Lyapunov functions",
                                   "value", out / "lyapunov.png", log=True, notes=notes)
    return figs


def plot_result(r: RunResult, label: str | None = None) -> RunResult:
    """``r`` with its figures drawn into ``r.out`` (``r.figures``: {name: path})."""
    notes: list[str] = []
    figs = plot_run(r.trajectory, r.optimal, r.metrics.values, r.out, label or r.problem.name,
                    r.trajectory.extra.get("collision_tol", 0.0), r.problem.state, notes)
    return replace(r, figures=figs, plot_notes=tuple(notes))
