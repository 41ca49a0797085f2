"""The harness's neighbour search and its fused controller steps change no bit of a run
(sim.c, issue 15 goal 2).

* Above 48 agents the near pairs are filtered each step from a Verlet list (pairs
  within R + skin, rebuilt when an agent moved more than 0.49 skin): the run must be
  the one the every-step cell-grid search gives, built with ``-DTVS_SKIN=0`` (the list
  then holds only the near pairs and is searched again whenever an agent moved), bit
  for bit, while the default build really reuses its list (fewer builds than steps)
  and the swarm gains and loses neighbours on the way.
* A Verlet list that does not fit the edge capacity falls back to skin 0: the same run.
* Euler's fused steps (NAME_control_gains evaluated by the harness) against the
  NAME_control call, ``-DTVS_FUSED=0``: the same run, single and double integrator.
* Below 48 agents the search is skipped at a step whose pairs cannot have changed
  (not at a record step): record_every = 10 against record_every = 1 (searched at every
  step), the same records bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench.harness import SCALING_SPEC, lattice
from codegen.emit import generate
from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.sim.harness.build import build_harness
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state

ROOT = Path(__file__).resolve().parent.parent
FIELDS = ("t", "x", "v", "min_distance", "edges_lost", "W", "W1", "max_phi_l1",
          "pi_phi_norm", "sign_switches", "edges")
DOUBLE = SCALING_SPEC.replace('dynamics = "single"', 'dynamics = "double"').replace(
    "tau = 1.0\n", "")


def _libs(text: str, tmp_path: Path, *variants: tuple[str, ...]):
    p = parse_spec(text)
    gen = tmp_path / "c"
    generate(derive(p), gen)
    return p, [load_harness(build_harness(gen, p.name, tmp_path / f"build{k}", defines=d), p.name)
               for k, d in enumerate(variants)]


def _same(a, b):
    assert (a.status, a.steps) == (b.status, b.steps)
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), f


@pytest.mark.parametrize("text, integrator", [(SCALING_SPEC, "euler"),
                                               (SCALING_SPEC, "implicit-sgn"),
                                               (DOUBLE, "euler")])
def test_verlet_list_is_the_every_step_search(text, integrator, tmp_path):
    p, (verlet, every) = _libs(text.format(N=60, box="3.0"), tmp_path, (), ("TVS_SKIN=0",))
    x0 = lattice(p.N, 1.0, seed=p.N)
    steps = 3000
    a = simulate(verlet, x0, None, steps * 1e-4, 1e-4, 7, integrator)
    b = simulate(every, x0, None, steps * 1e-4, 1e-4, 7, integrator)
    assert a.status == "ok"
    _same(a, b)
    assert a.edges.min() < a.edges.max()          # neighbours gained on the way
    builds = a.extra["neighbour_list_builds"]
    assert 1 < builds < steps // 4                # rebuilt, but far from every step
    assert b.extra["neighbour_list_builds"] > steps // 2


def test_verlet_overflow_falls_back_to_the_near_pairs(tmp_path):
    p, (lib,) = _libs(SCALING_SPEC.format(N=60, box="3.0"), tmp_path, ())
    x0 = lattice(p.N, 1.0, seed=p.N)
    a = simulate(lib, x0, None, 0.1, 1e-4, 5, "euler")
    cap = int(a.edges.max())                      # room for the near pairs, not the list
    b = simulate(lib, x0, None, 0.1, 1e-4, 5, "euler", edge_capacity=cap)
    assert b.extra["edge_capacity"] == cap
    _same(a, b)
    # the list stopped fitting on the way: from then on rebuilt at every step
    assert b.extra["neighbour_list_builds"] > 2 * a.extra["neighbour_list_builds"]


@pytest.mark.parametrize("spec", ["paper_single", "paper_double", "hexagon_single"])
def test_fused_euler_is_the_name_control_call(spec, tmp_path):
    p, (fused, call) = _libs((ROOT / "examples" / f"{spec}.toml").read_text(), tmp_path,
                             (), ("TVS_FUSED=0",))
    x0, v0 = initial_state(p)
    v0 = v0 if p.dynamics == "double" else None
    a = simulate(fused, x0, v0, 0.3, 1e-4, 10, "euler")
    b = simulate(call, x0, v0, 0.3, 1e-4, 10, "euler")
    assert a.status == "ok" and a.sign_switches.sum() > 0
    _same(a, b)
    # Below 48 agents a step whose pairs cannot have changed (every distance within the
    # last search's margin, sim_workspace.c skip_margin) is not searched; a record step
    # always is, so record_every = 1 searches at every step: the same run, bit for bit
    every = simulate(fused, x0, v0, 0.3, 1e-4, 1, "euler")
    sw = np.add.reduceat(every.sign_switches[1:], np.arange(0, len(every.t) - 1, 10))
    assert np.array_equal(a.t, every.t[::10]) and np.array_equal(a.x, every.x[::10])
    assert np.array_equal(a.v, every.v[::10]) and np.array_equal(a.edges, every.edges[::10])
    assert np.array_equal(a.sign_switches[1:], sw)

