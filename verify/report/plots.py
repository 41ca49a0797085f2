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


def plot_trajectories(traj: Trajectory, opt: OptimalTrajectory, title: str, path: Path) -> Path:
    """Agents' trajectories with the optimal trajectory x*(t) (the paper's Figs.
    sgldisfig / dblswarmfig; coordinates 1 and 2, or coordinate 1 vs t for m = 1)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    K, N, m = traj.x.shape
    colors = plt.cm.tab10(np.arange(N) % 10)
    if m >= 2:
        for k in range(N):
            ax.plot(traj.x[:, k, 0], traj.x[:, k, 1], lw=0.8, color=colors[k], label=f"agent {k + 1}"
                    if N <= 10 else None)
            ax.plot(traj.x[0, k, 0], traj.x[0, k, 1], "o", ms=3, color=colors[k])
            ax.plot(traj.x[-1, k, 0], traj.x[-1, k, 1], "s", ms=4, color=colors[k])
        c = traj.center()
        ax.plot(c[:, 0], c[:, 1], "k--", lw=1.2, label="centre of the agents")
        ax.plot(opt.x[:, 0], opt.x[:, 1], color="0.5", lw=2.5, alpha=0.5, label="optimal x*(t)")
        ax.set_xlabel("coordinate 1")
        ax.set_ylabel("coordinate 2")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        for k in range(N):
            ax.plot(traj.t, traj.x[:, k, 0], lw=0.8, color=colors[k])
        ax.plot(opt.t, opt.x[:, 0], color="0.5", lw=2.5, alpha=0.5, label="optimal x*(t)")
        ax.set_xlabel("t")
        ax.set_ylabel("x")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path)


def plot_series(t, series: dict, title: str, ylabel: str, path: Path, *, log=False,
                hlines: dict | None = None) -> Path:
    fig, ax = pyplot().subplots(figsize=(6.4, 3.6))
    for label, y in series.items():
        y = np.asarray(y, float)
        if log:
            y = np.where(y > 0, y, np.nan)
        ax.plot(t, y, lw=1.0, label=label)
    for label, (value, style) in (hlines or {}).items():
        ax.axhline(value, ls=style, color="k", lw=0.9, label=label)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_run(traj: Trajectory, opt: OptimalTrajectory, metrics: dict, out: Path, label: str,
             collision_tol: float) -> dict[str, Path]:
    """All figures of one run; returns {name: path}."""
    out.mkdir(parents=True, exist_ok=True)
    t = traj.t
    figs = {"trajectories": plot_trajectories(traj, opt, f"{label}: trajectories",
                                              out / "trajectories.png")}
    errs = {"‖mean x_i − x*‖": metrics["center_error"]}
    if "velocity_error" in metrics:
        errs["‖mean v_i − v*‖"] = metrics["velocity_error"]
        errs["max_i ‖v_i − v*‖"] = metrics["velocity_spread"]
    figs["center_error"] = plot_series(t, errs, f"{label}: tracking error", "error",
                                       out / "center_error.png", log=True)
    figs["min_distance"] = plot_series(
        t, {"min distance": traj.min_distance}, f"{label}: minimum inter-agent distance",
        "distance", out / "min_distance.png",
        hlines={"0": (0.0, "-"), f"collision tolerance {collision_tol:.2g}": (collision_tol, ":"),
                f"d = {metrics['d']:g}": (metrics["d"], "--")})
    figs["lambda2"] = plot_series(t, {"λ₂(L(t))": metrics["lambda2"]},
                                  f"{label}: algebraic connectivity", "λ₂", out / "lambda2.png",
                                  hlines={"0": (0.0, "-")})
    beta = metrics["beta"]
    if metrics["dynamics"] == "single":
        figs["beta_condition"] = plot_series(
            t, {"max_i ‖φ_i‖₁": metrics["max_phi_l1_series"]},
            f"{label}: gain condition of Theorem theoremswarm", "value",
            out / "beta_condition.png", hlines={f"β = {beta:g}": (beta, "--")})
    else:
        figs["beta_condition"] = plot_series(
            t, {"‖(Π⊗I)Φ‖₂ / √λ₂": metrics["gain_ratio"]},
            f"{label}: gain condition of Theorem theoremswarmdouble", "value",
            out / "beta_condition.png", hlines={f"β = {beta:g}": (beta, "--")})
    figs["lyapunov"] = plot_series(t, {"W": traj.W, "W1": traj.W1}, f"{label}: Lyapunov functions",
                                   "value", out / "lyapunov.png", log=True)
    return figs


def plot_result(r: RunResult, label: str | None = None) -> RunResult:
    """``r`` with its figures drawn into ``r.out`` (``r.figures``: {name: path})."""
    figs = plot_run(r.trajectory, r.optimal, r.metrics.values, r.out, label or r.problem.name,
                    r.trajectory.extra.get("collision_tol", 0.0))
    return replace(r, figures=figs)
