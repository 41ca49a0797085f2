"""Helpers shared by the test modules (``from common import spec_text``: pytest puts
``tests/`` on ``sys.path``, as for ``conftest``).

:func:`spec_text` is the one spec builder of the tests: the keys a test sets are
arguments, the dict is validated by :func:`symbolic.spec.problem_from_dict` and written
by the project's own writer :func:`symbolic.spec.dump_spec`, so a test never carries a
hand-written TOML copy of the format.  A spec that must be invalid, or whose exact text
is under test, stays a literal in its test."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from symbolic.spec import dump_spec, problem_from_dict


def spec_data(*, name: str, dynamics: str, agents: int, state: Sequence[str], cost: str,
              alpha: float, beta: float, tau: float | None = None,
              agent_costs: Mapping[int, str] | None = None,
              radius: float = 5.0, spacing: float | None = 0.5,
              potential: str | Mapping[str, str] | None = None,
              t_end: float | None = None, dt: float | None = None, seed: int | None = None,
              initial_box: float | None = None, integrator: str | None = None,
              positions: Sequence[Sequence[float]] | None = None,
              velocities: Sequence[Sequence[float]] | None = None,
              x_box: float | None = None, law: Mapping | None = None,
              parameters: Mapping | None = None, **tables: Mapping) -> dict:
    """The spec as the dict ``tomllib`` would read.  Every argument left at None is a key
    not written (the loader's default).  ``tau`` is only written when given (a double
    integrator has none); ``agent_costs`` are the ``[agent.K]`` overrides; ``potential``
    is ``"barrier"`` or ``{"initial": ..., "other": ...}``; ``spacing=None`` leaves the
    spacing to a ``swarm`` table in ``tables``.  ``tables``: more top-level tables, merged
    into the ones built here (e.g. ``swarm={"formation": ...}``)."""
    gains = {"alpha": alpha, "beta": beta}
    if tau is not None:
        gains["tau"] = tau
    swarm: dict = {"radius": radius}
    if spacing is not None:
        swarm["spacing"] = spacing
    if potential is not None:
        swarm["potential"] = dict(potential) if isinstance(potential, Mapping) else potential
    data: dict = {"name": name, "dynamics": dynamics, "agents": agents, "state": list(state),
                  "cost": cost, "gains": gains, "swarm": swarm}
    if agent_costs:
        data["agent"] = {str(k): {"cost": c} for k, c in agent_costs.items()}
    sim = {k: v for k, v in (("t_end", t_end), ("dt", dt), ("seed", seed),
                             ("initial_box", initial_box), ("integrator", integrator))
           if v is not None}
    if positions is not None:
        sim["positions"] = [list(row) for row in positions]
    if velocities is not None:
        sim["velocities"] = [list(row) for row in velocities]
    if sim:
        data["simulation"] = sim
    if x_box is not None:
        data["checks"] = {"x_box": x_box}
    if law is not None:
        data["law"] = dict(law)
    if parameters is not None:
        data["parameters"] = dict(parameters)
    for key, table in tables.items():
        data[key] = {**data.get(key, {}), **table}
    return data


def spec_text(**kw) -> str:
    """The TOML text of the spec :func:`spec_data` builds from ``kw`` (validated: a bad
    value is a SpecError naming its key here), written by :func:`symbolic.spec.dump_spec`."""
    return dump_spec(problem_from_dict(spec_data(**kw)))
