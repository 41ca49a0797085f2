"""tvswarm's verification engine and commands, in layers (each imports only downward):

- :mod:`verify.cli` — the ``tvswarm`` command line, one module per command;
- :mod:`verify.report` (plots, Markdown, ``tvswarm paper``), :mod:`verify.testing`
  (Hypothesis strategies, theorem properties, ``tvswarm fuzz``) and :mod:`verify.sweep`
  (gain sweeps on Dask) — independent of each other;
- :mod:`verify.theory` — proof-step checks (Theorems theoremswarm and
  theoremswarmdouble), gain conditions on β (sampled and certified), the check report;
- :mod:`verify.sim` — the C harness (build, load, run), initial states, trajectories,
  the NumPy reference, x*(t), metrics and the one-spec pipeline.

Below them: :mod:`codegen` (C) and :mod:`symbolic` (spec, derivations, geometry).  The
contracts are in pyproject.toml ([tool.importlinter]) and tests/test_architecture.py
runs them.
"""
