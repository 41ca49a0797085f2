"""tvswarm's symbolic layer: specs, derivations, numbers and LaTeX (README, "Python API").

The public names, imported on first use (``import symbolic`` itself costs nothing):

* :func:`load_spec` / :func:`parse_spec` / :func:`dump_spec` — a TOML spec to a
  :class:`Problem` and back (errors: :class:`SpecError`, :class:`ExprError`, naming the key);
* :func:`derive` — every term of every agent (a :class:`Derivation`);
* :func:`agent_matrices` — one agent's terms as plain SymPy matrices (:class:`PlainTerms`,
  φ_i and S_i written out), :func:`symbolic_index_terms` — the same with the agent index i
  kept symbolic (:data:`AGENT_INDEX`);
* :class:`NumericTerms` — the terms evaluated with NumPy (grad, hessian, phi, S, control);
* :func:`check_assumptions` — the theorems' premises on the costs, with diagnoses;
* :func:`latex` — LaTeX with readable names (``5 p_{x}``), :func:`render_latex` /
  :func:`render_text` / :func:`render_json` — a whole derivation.

Simulation lives one layer up: :func:`verify.sim.simulate` returns a
:class:`verify.sim.trajectory.Trajectory`.
"""

from __future__ import annotations

import importlib

# ``derive`` names both a submodule and its main function: bind the function now, or the
# first ``import symbolic.derive`` anywhere would replace it by the module.
from .derive import derive  # noqa: E402,F401

_HOME = {
    "load_spec": "spec", "parse_spec": "spec", "dump_spec": "spec", "Problem": "spec",
    "SpecError": "spec", "ExprError": "expr",
    "derive": "derive", "Derivation": "derive", "AgentTerms": "derive",
    "agent_matrices": "api", "symbolic_index_terms": "api", "PlainTerms": "api",
    "AGENT_INDEX": "api", "latex": "api",
    "NumericTerms": "numeric", "check_assumptions": "assumptions",
    "render_latex": "render", "render_text": "render", "render_json": "render",
}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'symbolic' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
