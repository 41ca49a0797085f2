"""tvswarm's symbolic layer: specs, derivations, numbers and LaTeX (docs/reference/python-api.md).

The public names (each imported on first use, so that ``import symbolic`` loads no
SymPy):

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

The modules:

- :mod:`symbolic.spec` — TOML → frozen :class:`~symbolic.spec.Problem`
  (``load_spec``, ``parse_spec``) and back (``dump_spec``); errors name the key;
- :mod:`symbolic.expr` — the whitelist parser of cost and potential expressions (no eval);
- :mod:`symbolic.derive` — exact SymPy terms per agent (∇f_i, H_i, φ_i, S_i …; products
  with H⁻¹ as LDLᵀ programs, :mod:`symbolic.program`), :mod:`symbolic.potential`;
- :mod:`symbolic.casadi_terms` — the same terms derived independently in CasADi, and the
  cross-check;
- :mod:`symbolic.numeric` — the terms evaluated with NumPy behind the interface the
  compiled C answers too (:class:`~symbolic.numeric.ControllerTerms`);
  :mod:`symbolic.evaluate` — 30-digit SymPy evaluation;
- :mod:`symbolic.assumptions`, :mod:`symbolic.diagnostics` — Assumption as1, the σx + g_i
  premise, bounded g_i, Definition defswarm, and where and why a premise fails;
  :mod:`symbolic.intervals` — interval arithmetic and branch and bound (python-flint);
- :mod:`symbolic.render` — text, LaTeX and JSON of a derivation;
- leaves shared by every layer: :mod:`symbolic.geometry` (neighbour graph) and
  :mod:`symbolic.reporting` (the report protocol).
"""

from __future__ import annotations

import importlib
import sys
import types


class _Package(types.ModuleType):
    """``derive`` names both a submodule and its main function: the import system binds
    the package attribute to the submodule when it first loads it, and this keeps the
    function there instead (as a bound-at-import ``from .derive import derive`` did,
    which loaded SymPy with the package)."""

    def __setattr__(self, name, value):
        if name == "derive" and isinstance(value, types.ModuleType):
            value = value.derive
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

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
