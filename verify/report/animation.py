"""`tvswarm simulate --animate`: the swarm tracking x*(t) as an animated GIF.

The agents, their centre and x*(t) (Eq. xstar1's minimiser of Σ f_i, computed
independently of the controller) are drawn at evenly spaced records, with a short trail,
and written by matplotlib's Pillow writer (no ffmpeg needed).  For m = 1 the frame is
position against time; for m ≥ 2 it is the plane of the first two coordinates."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from verify.sim.pipeline import RunResult

from .plots import pyplot

#: frames of the animation, frames per second, dots per inch of each frame
FRAMES, FPS, DPI = 80, 16, 80
#: records of history drawn behind each agent, as a share of the run
TRAIL = 0.08


def frame_records(K: int, frames: int = FRAMES) -> np.ndarray:
    """The record indices drawn: ``frames`` evenly spaced over 0..K-1, first and last
    included (fewer when the run has fewer records)."""
    return np.unique(np.linspace(0, K - 1, min(frames, K)).round().astype(int))


def _limits(values: np.ndarray, pad: float = 0.05) -> tuple[float, float]:
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    span = max(hi - lo, 1e-9)
    return lo - pad * span, hi + pad * span


def animate(r: RunResult, path: Path, frames: int = FRAMES, fps: int = FPS) -> Path:
    """Write the GIF of run ``r`` to ``path``; return ``path``."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    plt = pyplot()
    tr, opt = r.trajectory, r.optimal
    ok = np.isfinite(tr.x).all(axis=(1, 2))
    t, x, xs = tr.t[ok], tr.x[ok], opt.x[ok]
    idx = frame_records(len(t), frames)
    N, m = x.shape[1], x.shape[2]
    names = list(r.problem.state)
    trail = max(1, int(TRAIL * len(t)))
    fig, ax = plt.subplots(figsize=(4.6, 4.6))
    if m == 1:
        ax.set_xlim(t[0], t[-1])
        ax.set_ylim(*_limits(np.concatenate([x[:, :, 0].ravel(), xs[:, 0]])))
        ax.set_xlabel("t")
        ax.set_ylabel(names[0])
        coords = lambda k, sl: (t[sl], x[sl, k, 0])
        star = lambda sl: (t[sl], xs[sl, 0])
    else:
        (x0, x1), (y0, y1) = (_limits(np.concatenate([x[:, :, k].ravel(), xs[:, k]]))
                              for k in (0, 1))
        half = 0.5 * max(x1 - x0, y1 - y0)         # one scale on both axes, all in view
        ax.set_xlim(0.5 * (x0 + x1) - half, 0.5 * (x0 + x1) + half)
        ax.set_ylim(0.5 * (y0 + y1) - half, 0.5 * (y0 + y1) + half)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        coords = lambda k, sl: (x[sl, k, 0], x[sl, k, 1])
        star = lambda sl: (xs[sl, 0], xs[sl, 1])
    colors = plt.cm.viridis(np.linspace(0, 0.9, N))
    trails = [ax.plot([], [], lw=0.8, color=colors[k])[0] for k in range(N)]
    dots = ax.scatter(np.zeros(N), np.zeros(N), s=22, color=colors, zorder=3)
    centre, = ax.plot([], [], "k+", ms=10, mew=1.5, label="centre of the agents")
    target, = ax.plot([], [], "o", ms=9, mfc="none", mec="red", mew=1.5, label="x*(t)")
    path_star, = ax.plot([], [], color="red", lw=1, alpha=0.4)
    ax.legend(loc="upper right", fontsize=7)
    title = ax.set_title("")

    def draw(j):
        k_rec = idx[j]
        sl = slice(max(0, k_rec - trail), k_rec + 1)
        for k in range(N):
            trails[k].set_data(*coords(k, sl))
        now = slice(k_rec, k_rec + 1)
        dots.set_offsets(x[k_rec, :, :2] if m > 1
                         else np.column_stack([np.full(N, t[k_rec]), x[k_rec, :, 0]]))
        c = x[k_rec].mean(axis=0)
        centre.set_data(*(([t[k_rec]], [c[0]]) if m == 1 else ([c[0]], [c[1]])))
        target.set_data(*star(now))
        path_star.set_data(*star(slice(0, k_rec + 1)))
        title.set_text(f"{r.problem.name}: t = {t[k_rec]:.3g}, |centre − x*| = "
                       f"{np.linalg.norm(c - xs[k_rec]):.2g}")
        return (*trails, dots, centre, target, path_star, title)

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=DPI)
    plt.close(fig)
    return Path(path)
