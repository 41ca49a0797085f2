"""The harness's single-integrator Euler step evaluates NAME_control_gains' steps itself
(sim.c, TVS_FUSED: s_i and the switch-counting floor from the control's own
NAME_potential_grad calls).  Its u must be NAME_control's bit for bit: at every record
the recorded u (rec_v of the single integrator) is compared with NAME_control called
directly (tvs_control_loop) at the recorded state, time and neighbours.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench import specs
from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.sim.harness.loader import control_loop, load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("spec", ["paper_single", "hexagon_single"])
def test_euler_u_is_name_control_bit_for_bit(spec, tmp_path):
    text = (specs.paper(spec) if spec == "paper_single"
            else (ROOT / "examples" / f"{spec}.toml").read_text())
    p = parse_spec(text)
    lib = load_harness(generate_and_build(derive(p), tmp_path / spec), p.name)
    x0, _ = initial_state(p)
    tr = simulate(lib, x0, None, 0.5, 1e-3, 50, "euler")
    assert tr.status == "ok" and len(tr.t) >= 10
    n_init = int(tr.edges[0])
    checked = 0
    for q in range(len(tr.t)):
        # control_loop passes every near pair as initial: compare where that holds
        if tr.edges[q] != n_init or tr.edges_lost[q] != 0:
            continue
        u, _ = control_loop(lib, tr.x[q], None, float(tr.t[q]), reps=1)
        assert np.array_equal(u, tr.v[q]), f"record {q}: max |du| = {np.abs(u - tr.v[q]).max()}"
        checked += 1
    assert checked >= 10
