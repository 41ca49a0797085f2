"""Gain sweeps over a grid × seeds on Dask (``tvswarm sweep``); the overview is in
:mod:`verify.sweep.engine`.

* :mod:`.grid` -- ``--grid`` parsing, grid points, the input errors;
* :mod:`.store` -- the resumable ``runs.csv`` (columns, keys, append / read) and the
  ``sweep.json`` settings check;
* :mod:`.bundle` -- the generated C shipped with the tasks, built once per worker;
* :mod:`.runner` -- the Dask tasks (:func:`run_batch`, :func:`simulate_one`);
* :mod:`.isolate` -- ``--run-timeout``: runs in a forked child, stopped when they hang;
* :mod:`.cluster` -- connecting to Dask, submitting batches, faults, writing rows;
* :mod:`.summary` -- per grid point statistics and ``summary.csv``;
* :mod:`.plots` -- heat maps and curves with the certified β bound;
* :mod:`.engine` -- :func:`run_sweep`, which runs (or resumes) a sweep end to end.
"""

from .engine import DEFAULT_DT, DEFAULT_SEEDS, DEFAULT_T_END, MAX_BATCH, SweepResult, run_sweep
from .bundle import CBundle, WorkerSetupError, make_bundle
from .grid import Axis, GridError, SweepError, check_axes, grid_points, parse_grid
from .runner import run_batch, simulate_one
from .store import COLUMNS, STATUS_TIMEOUT, read_runs, rows_to_text, run_key
from .summary import summarize

__all__ = ["CBundle", "STATUS_TIMEOUT", "WorkerSetupError", "make_bundle", "COLUMNS", "DEFAULT_DT", "DEFAULT_SEEDS", "DEFAULT_T_END", "MAX_BATCH", "Axis",
           "GridError", "SweepError", "SweepResult", "check_axes", "grid_points", "parse_grid",
           "rows_to_text", "run_batch",
           "read_runs", "run_key", "run_sweep", "simulate_one", "summarize"]
