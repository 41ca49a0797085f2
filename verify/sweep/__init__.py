"""Gain sweeps over a grid × seeds on Dask (``tvswarm sweep``): grid parsing, the Dask
runs, the resumable runs.csv and the heat maps.  See :mod:`verify.sweep.engine`."""

from .engine import (COLUMNS, DEFAULT_DT, DEFAULT_SEEDS, DEFAULT_T_END, MAX_BATCH, Axis,
                     GridError, SweepError, SweepResult, check_axes, grid_points, parse_grid, rows_to_text, run_batch,
                     read_runs, run_key, run_sweep, simulate_one, summarize)

__all__ = ["COLUMNS", "DEFAULT_DT", "DEFAULT_SEEDS", "DEFAULT_T_END", "MAX_BATCH", "Axis",
           "GridError", "SweepError", "SweepResult", "check_axes", "grid_points", "parse_grid",
           "rows_to_text", "run_batch",
           "read_runs", "run_key", "run_sweep", "simulate_one", "summarize"]
