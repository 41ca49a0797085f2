"""`tvswarm simulate --animate` (verify.report.animation): a GIF of the swarm tracking
x*(t), written by matplotlib's Pillow writer.  One short run (0.3 s of Example 1)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from symbolic.spec import load_spec
from verify.cli import command_parser
from verify.report.animation import animate, frame_records
from verify.sim.pipeline import run_spec, with_overrides

ROOT = Path(__file__).resolve().parents[1]


def test_frame_records_are_even_and_keep_both_ends():
    idx = frame_records(2001, 80)
    assert idx[0] == 0 and idx[-1] == 2000 and len(idx) == 80
    assert np.all(np.diff(idx) > 0) and np.ptp(np.diff(idx)) <= 1
    assert list(frame_records(3, 80)) == [0, 1, 2]          # fewer records than frames


def test_animation_is_a_gif_with_one_frame_per_drawn_record(tmp_path):
    p = with_overrides(load_spec(ROOT / "examples/paper_single.toml"), t_end=0.3, dt=1e-3)
    with tempfile.TemporaryDirectory() as d:
        r = run_spec(p, Path(d), log=lambda *a: None, write_files=False, checks=False)
    gif = animate(r, tmp_path / "a.gif", frames=6, fps=10)
    assert gif.read_bytes()[:6] == b"GIF89a"
    with Image.open(gif) as im:
        assert im.n_frames == len(frame_records(len(r.trajectory.t), 6)) == 6
        first = np.asarray(im.convert("RGB"))
        im.seek(5)
        last = np.asarray(im.convert("RGB"))
    assert first.shape == last.shape and (first != last).any()     # the swarm moved


def test_simulate_takes_animate():
    args = command_parser("simulate").parse_args(["s.toml", "--out", "o", "--animate"])
    assert args.animate is True
    assert command_parser("simulate").parse_args(["s.toml", "--out", "o"]).animate is False
