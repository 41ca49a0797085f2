"""The symbolic layer (lowest but for its leaves): everything derived from the spec.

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
