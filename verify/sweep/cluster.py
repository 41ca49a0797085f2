"""The client side of a sweep on Dask: connect (:func:`connect`), submit batches and
write their rows as they come back (:func:`execute`).

* ``--scheduler ADDRESS``: a running Dask scheduler (``dask scheduler``) with workers
  (``dask worker ADDRESS``) on any machines -- nothing is shared but the network.  An
  address that does not answer within :data:`CONNECT_TIMEOUT` seconds, or a scheduler
  without a worker after :data:`WORKER_WAIT` seconds, is a :class:`SweepError` naming it.
  Without it, a ``distributed.LocalCluster`` (one single-threaded worker process per
  core).
* Each τ's C bundle (:mod:`.bundle`) enters the task graph once, as a small task every
  batch of that τ depends on, so a worker fetches it once, and if the worker holding it
  dies the scheduler recomputes it elsewhere.
* Faults.  A worker that dies (SIGKILL, a lost machine) costs nothing: the scheduler
  re-runs its unfinished batches on the other workers, and each batch's rows are
  written once, when its result reaches the client.  A batch that killed
  ``distributed.scheduler.allowed-failures`` workers (``KilledWorker``; e.g. a run that
  crashes its process) is recorded as error rows.  A worker that cannot be set up
  (:class:`.bundle.WorkerSetupError`: no C compiler, ...) stops the sweep with an error
  naming it; so does losing the scheduler.  Rows already written stay; running the same
  command again resumes.
* Only this process writes runs.csv: one append + fsync per finished batch, never a key
  that is already there.
"""

from __future__ import annotations

import math
import os
import sys
import time

from .bundle import WorkerSetupError
from .grid import SweepError
from .runner import run_batch
from .store import STATUS_ERROR, append_rows, row_key

MAX_BATCH = 50
CONNECT_TIMEOUT = 5.0      # seconds to reach --scheduler
WORKER_WAIT = 60.0         # seconds for a first worker to join --scheduler


def connect(scheduler: str | None, n_workers: int | None, processes: bool):
    """(client, local cluster or None)."""
    import logging

    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except Exception as exc:   # OSError, TimeoutError, ValueError for a bad address
            raise SweepError(f"--scheduler: cannot reach the Dask scheduler at {scheduler!r} "
                             f"within {CONNECT_TIMEOUT:g} s ({type(exc).__name__}: {exc})") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except Exception:
            client.close()
            raise SweepError(f"--scheduler: the Dask scheduler at {scheduler!r} has no "
                             f"workers (none joined within {WORKER_WAIT:g} s); start "
                             f"`dask worker {scheduler}` on the machines") from None
        return client, None
    n = n_workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _batches(pending, batch: int | None, workers: int):
    by_tau: dict = {}
    for p, s in pending:
        by_tau.setdefault(p["tau"], []).append((p["alpha"], p["beta"], s))
    size = batch or max(1, min(MAX_BATCH, math.ceil(len(pending) / (8 * max(1, workers)))))
    for tau, items in by_tau.items():
        for k in range(0, len(items), size):
            yield tau, items[k:k + size]


def _bundle_value(bundle):
    return bundle


def execute(client, pending, spec_text, settings, bundles, csv_path, done: set, batch,
            run_timeout, progress, log, where: str):
    """Run ``pending`` [(point, seed), ...]; append rows to ``csv_path`` whose keys are not
    in ``done`` (updated).  Returns (runs executed, seconds, workers)."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker
    from tqdm import tqdm

    workers = len(client.scheduler_info().get("workers", {})) or 1
    log(f"[sweep] {len(pending)} runs on {workers} Dask worker(s) ({where}) ...")
    bundle_futs = {tau: client.submit(_bundle_value, b, pure=False) for tau, b in bundles.items()}
    futures = {}
    for tau, items in _batches(pending, batch, workers):
        fut = client.submit(run_batch, spec_text, settings, bundle_futs[tau], tau, items,
                            run_timeout, pure=False)
        futures[fut] = (tau, items)
    start = time.perf_counter()
    show = sys.stderr.isatty() if progress is None else progress
    try:
        with tqdm(total=len(pending), unit="run", desc="sweep", disable=not show,
                  file=sys.stderr) as bar:
            for fut in as_completed(list(futures), loop=client.loop):
                tau, items = futures.pop(fut)
                try:
                    rows = fut.result()
                except WorkerSetupError as exc:
                    raise SweepError(f"{exc}; fix that worker (or stop it) and run the same "
                                     f"command again to resume") from None
                except KilledWorker as exc:
                    rows = [{"alpha": a, "beta": b, "tau": tau, "seed": s,
                             "status": STATUS_ERROR, "message": "task killed its workers",
                             "error": f"KilledWorker: {exc}"} for a, b, s in items]
                except Exception as exc:
                    raise SweepError(f"the Dask cluster ({where}) failed: "
                                     f"{type(exc).__name__}: {exc}; the runs finished so far "
                                     f"are in {csv_path}, run the same command again to "
                                     f"resume") from None
                fresh = []
                for r in rows:
                    k = row_key(r)
                    if k not in done:
                        done.add(k)
                        fresh.append(r)
                if fresh:
                    append_rows(csv_path, fresh)
                bar.update(len(rows))
    finally:
        for fut in futures:
            fut.cancel()
    return len(pending), time.perf_counter() - start, workers
