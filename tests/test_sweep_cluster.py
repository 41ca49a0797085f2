"""tvswarm sweep on a real Dask cluster: a `dask scheduler` and `dask worker` processes on
127.0.0.1 (verify.sweep.processes), no shared file system, faults survived.

The workers run in their own working directories with their own TMPDIR, never the
sweep's --out.  They get TVSWARM_SWEEP_TEST_FAULT=sleep=S (verify.sweep.runner: every
run first sleeps S seconds) so that a sweep lasts long enough to be interrupted; nothing
here measures time.
"""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from verify import sweep
from verify.cli import main
from verify.sweep.processes import REPO, DaskProcesses, free_port
from verify.sweep.runner import FAULT_ENV

from test_sweep import TINY

SLOW = {FAULT_ENV: "sleep=0.05"}
RUN = ["--t-end", "0.2", "--dt", "2e-3"]


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "tiny.toml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="module")
def dask2(tmp_path_factory):
    """A scheduler and two workers (w1, w2), each its own process group."""
    dp = DaskProcesses(tmp_path_factory.mktemp("cluster"), env=SLOW)
    try:
        dp.add_worker("w1")
        dp.add_worker("w2")
        dp.wait_for_workers(2)
        yield dp
    finally:
        dp.stop()
        assert all(p.returncode is not None for p in dp.procs.values())


def _strict_rows(path: Path) -> list[dict]:
    """runs.csv read strictly: every line complete, every row parseable with all columns."""
    data = path.read_bytes()
    assert data.endswith(b"\n"), "torn last line"
    rows = list(csv.reader(io.StringIO(data.decode())))
    assert tuple(rows[0]) == sweep.COLUMNS
    assert len(rows) - 1 == data.count(b"\n") - 1        # one physical line per row
    for r in rows[1:]:
        assert len(r) == len(sweep.COLUMNS), r
    return [dict(zip(rows[0], r)) for r in rows[1:]]


def _keys(rows) -> list[tuple]:
    return [sweep.run_key(r["alpha"], r["beta"], r["tau"], r["seed"]) for r in rows]


def _data_rows(path: Path) -> int:
    return max(0, path.read_bytes().count(b"\n") - 1) if path.exists() else 0


def _wait(cond, what: str, proc=None, limit: float = 300.0) -> None:
    """Poll ``cond``; the limit only keeps a broken test from hanging CI."""
    end = time.monotonic() + limit
    while not cond():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"{what}: the process ended first ({proc.returncode})")
        if time.monotonic() > end:
            pytest.fail(f"{what}: not reached")
        time.sleep(0.02)


def test_external_scheduler_no_shared_filesystem(dask2, spec, tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["sweep", str(spec), "--grid", "beta=2:4:2", "--seeds", "3",
               *RUN, "--batch", "2", "--scheduler", dask2.address, "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert "on 2 worker(s)" in captured.out
    rows = _strict_rows(out / "runs.csv")
    want = {sweep.run_key(1.0, b, 1.0, s) for b in (2.0, 4.0) for s in range(3)}
    assert sorted(_keys(rows)) == sorted(want)
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    names = dask2.worker_names()
    assert {r["worker"] for r in rows} <= {f"{n} ({a})" for n, a in names.items()}
    # the libraries were built in the workers' own TMPDIRs, none in --out
    assert not list(out.rglob("*.so"))
    built = [f for w in ("w1", "w2") for f in dask2.dirs(w)[1].glob("tvswarm-sweep-*/*/build/*.so")]
    assert len({f.parent.parent.name for f in built}) == 1     # one C digest (one tau)
    for w in ("w1", "w2"):
        assert not dask2.dirs(w)[0].resolve().is_relative_to(out.resolve())


def test_sigkill_one_worker_mid_sweep(dask2, spec, tmp_path):
    # w3's runs are slow, so it holds a batch for a while when it is killed
    dask2.add_worker("w3", env={FAULT_ENV: "sleep=0.5"})
    dask2.wait_for_workers(3)
    out = tmp_path / "out"
    axes = sweep.parse_grid("beta=2:4:2")
    result = {}

    def go():
        try:
            result["res"] = sweep.run_sweep(spec, axes, out, seeds=40, t_end=0.2, dt=2e-3,
                                            scheduler=dask2.address, batch=2, plots=False,
                                            progress=False)
        except BaseException as exc:       # reported by the main thread
            result["exc"] = exc

    t = threading.Thread(target=go)
    t.start()
    try:
        csv_path = out / "runs.csv"
        _wait(lambda: "exc" in result or dask2.processing("w3"), "w3 running a batch")
        assert "exc" not in result, result.get("exc")
        before = _data_rows(csv_path)
        dask2.kill("w3")                                       # SIGKILL
        assert before < 80, "the sweep ended before the worker was killed"
    finally:
        t.join()
    assert "exc" not in result, result.get("exc")
    rows = _strict_rows(out / "runs.csv")
    keys = _keys(rows)
    assert len(keys) == len(set(keys)) == 80                   # every run exactly once
    assert set(keys) == {sweep.run_key(1.0, b, 1.0, s) for b in (2.0, 4.0) for s in range(40)}
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["error"]]
    assert not any(r["worker"].startswith("w3 ") for r in rows[before:])
    assert result["res"].executed == 80 and result["res"].failed == 0


def test_sigkill_client_then_resume(dask2, spec, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--grid", "beta=2:4:2", "--seeds", "30", *RUN, "--batch", "2",
            "--scheduler", dask2.address, "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    client_dir = tmp_path / "client"
    client_dir.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "verify.cli", *args], cwd=client_dir, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        _wait(lambda: _data_rows(out / "runs.csv") >= 2, "two rows written", proc)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = _data_rows(out / "runs.csv")
    assert 2 <= before < 60, "the sweep ended before the client was killed"

    rc = main(args)                         # the same command again
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert "60 runs (" in captured.out and "resumed from runs.csv" in captured.out
    rows = _strict_rows(out / "runs.csv")
    keys = _keys(rows)
    assert len(keys) == len(set(keys)) == 60
    assert set(keys) == {sweep.run_key(1.0, b, 1.0, s) for b in (2.0, 4.0) for s in range(30)}
    assert all(r["status"] == "ok" for r in rows)


def test_run_timeout_stops_a_hung_run_and_the_sweep_goes_on(spec, tmp_path, monkeypatch):
    monkeypatch.setenv(FAULT_ENV, "hang_seed=1")          # in-process worker: this env
    monkeypatch.setenv("TVSWARM_SWEEP_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out"
    res = sweep.run_sweep(spec, sweep.parse_grid("beta=2:2:1"), out, seeds=3, t_end=0.2,
                          dt=2e-3, n_workers=1, processes=False, batch=3, run_timeout=3,
                          plots=False, progress=False)
    rows = {int(r["seed"]): r for r in _strict_rows(out / "runs.csv")}
    assert sorted(rows) == [0, 1, 2] and res.failed == 1
    assert rows[0]["status"] == rows[2]["status"] == "ok"   # seed 2 ran after the kill
    assert rows[1]["status"] == "timeout"
    assert rows[1]["error"] == "stopped after the --run-timeout of 3 s"
    assert float(rows[1]["run_seconds"]) >= 3
    summary = res.summary[0]
    assert summary["runs"] == 3 and summary["errors"] == 1


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_bad_run_timeout_exit_2(spec, tmp_path, capsys, value):
    rc = main(["sweep", str(spec), "--grid", "beta=2:4:2", "--run-timeout", value,
               "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "--run-timeout" in capsys.readouterr().err


def test_unreachable_scheduler_exit_2_naming_it(spec, tmp_path, capsys):
    address = f"tcp://127.0.0.1:{free_port()}"             # nothing listens there
    rc = main(["sweep", str(spec), "--grid", "beta=2:4:2", "--scheduler", address,
               "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2
    assert "--scheduler" in err and address in err


def test_worker_without_c_compiler_names_the_worker(spec, tmp_path, capsys):
    with DaskProcesses(tmp_path / "cluster") as dp:
        dp.add_worker("nocc", env={"CC": "/nonexistent/cc"})
        dp.wait_for_workers(1)
        address = dp.worker_names()["nocc"]
        rc = main(["sweep", str(spec), "--grid", "beta=2:4:2", *RUN, "--scheduler", dp.address,
                   "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"worker nocc ({address}) cannot build the simulation harness" in err
    assert "/nonexistent/cc" in err and "not found" in err
    assert all(p.returncode is not None for p in dp.procs.values())
