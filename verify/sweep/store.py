"""The resumable record of a sweep: ``DIR/runs.csv`` (one row per run, keyed by α, β, τ,
seed; :data:`COLUMNS`), appended once per finished batch with fsync, read back with a
partly written last line dropped, and the ``DIR/sweep.json`` settings check that keeps
a resumption consistent with the sweep it continues.  Only the client (the process
running :func:`verify.sweep.run_sweep`) writes here, holding :func:`sweep_lock`; workers
return rows.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from .grid import SweepError


KEY_COLUMNS = ("alpha", "beta", "tau", "seed")
STATUS_COLUMNS = ("status", "error", "message")
METRIC_COLUMNS = (
    "schema", "spec", "dynamics", "N", "m", "R", "d", "integrator", "dt",
    "t_end_requested", "t_end_reached", "failure_time", "failure_agents", "xstar_method",
    "center_error_tail_max", "min_distance", "edges_lost", "lambda2_min",
    "sign_switches_total", "wall_seconds", "agent_steps_per_second", "steps",
    "velocity_error_tail_max", "velocity_center_error_tail_max", "gain_ratio_max",
    "law", "sign_switches_per_second", "formation_error_tail_max",
    "weighted_center_error_tail_max", "beta_max",
    "formation_reached", "formation_verdict", "formation_tol", "formation_reached_at",
    "formation_frozen_at", "formation_pairs", "spacing_uniform",
    "lambda2_method", "lambda2_records",
    # law estimator (verify.sim.metrics.estimator_metrics)
    "estimator_centre_agreed_at", "estimator_beta_required", "estimator_beta_required_all",
    "estimator_gain_holds_from", "estimator_spread_tail_max", "agent_error_tail_max",
)
DERIVED_COLUMNS = ("max_phi_l1_max", "max_phi_linf_max", "W_tail_max", "W1_tail_max",
                   "W_final", "sign_switch_rate_mean", "run_seconds")
#: the Dask worker that ran the row ("NAME (tcp://HOST:PORT)")
WORKER_COLUMNS = ("worker",)
COLUMNS = KEY_COLUMNS + STATUS_COLUMNS + METRIC_COLUMNS + DERIVED_COLUMNS + WORKER_COLUMNS
STATUS_ERROR = "error"
STATUS_TIMEOUT = "timeout"      # stopped by --run-timeout (verify.sweep.isolate)
#: statuses of rows without simulation metrics
NOT_SIMULATED = (STATUS_ERROR, STATUS_TIMEOUT)


def run_key(alpha, beta, tau, seed) -> tuple:
    return (float(alpha), float(beta), None if tau in (None, "") else float(tau), int(seed))


def _clean(text) -> str:
    """One physical CSV line per row: no newlines inside fields."""
    return " | ".join(str(text).splitlines()) if text is not None else ""

def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return _clean(v)


def rows_to_text(rows: Sequence[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in COLUMNS])
    return buf.getvalue()


def append_rows(path: Path, rows: Sequence[dict]) -> None:
    """Append one batch: a single write of complete lines, then fsync."""
    text = rows_to_text(rows)
    new = not path.exists() or path.stat().st_size == 0
    if new:
        head = io.StringIO()
        csv.writer(head, lineterminator="\n").writerow(COLUMNS)
        text = head.getvalue() + text
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        data = text.encode()
        while data:
            n = os.write(fd, data)
            data = data[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


def read_runs(path: Path) -> list[dict]:
    """Rows of runs.csv as dicts of strings.  A last line without its newline (a write
    cut short) is removed from the file; rows with the wrong field count are ignored."""
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with open(path, "r+b") as f:
            f.truncate(cut)
        data = data[:cut]
    reader = csv.reader(io.StringIO(data.decode()))
    header = next(reader, None)
    if header is None:
        return []
    if tuple(header) != COLUMNS:
        raise SweepError(f"{path}: columns differ from this version of tvswarm sweep; "
                         f"use a new --out directory")
    return [dict(zip(header, r)) for r in reader if len(r) == len(header)]


def _float(s) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def row_key(r: dict) -> tuple:
    return run_key(r["alpha"], r["beta"], r["tau"], r["seed"])


def _config_check(out: Path, config: dict) -> None:
    f = out / "sweep.json"
    if f.exists():
        old = json.loads(f.read_text()).get("config")
        if old is not None and old != config:
            diff = sorted(k for k in set(old) | set(config) if old.get(k) != config.get(k))
            raise SweepError(f"{out} holds a sweep with other settings ({', '.join(diff)}); "
                             f"use a new --out directory or the same settings to resume")


@contextlib.contextmanager
def sweep_lock(out: Path):
    """Hold ``DIR/.sweep.lock`` (flock) while writing DIR; a second sweep into the same
    DIR fails with SweepError instead of interleaving rows.  The kernel drops the lock
    when the process dies, so a killed sweep never leaves it behind."""
    path = Path(out) / ".sweep.lock"
    f = open(path, "a")
    try:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepError(f"--out: {out}: another tvswarm sweep is writing this directory "
                             f"(lock {path})") from None
        yield
    finally:
        f.close()
