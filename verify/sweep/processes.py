"""A Dask scheduler and workers as separate processes on this machine (``dask scheduler``
and ``dask worker``, loopback only), as on a cluster: for the tests, the scale bench and
trying ``tvswarm sweep --scheduler`` before going to several machines.

    with DaskProcesses(root) as dp:          # scheduler on tcp://127.0.0.1:<free port>
        dp.add_worker("w1"); dp.add_worker("w2")
        dp.wait_for_workers(2)
        run_sweep(..., scheduler=dp.address)

Each process gets its own working directory and ``TMPDIR`` under ``root/<name>`` (so a
worker's build cache is its own), its own session (process group), stdout and stderr in
``root/<name>/log.txt``, and ``PYTHONPATH`` pointing at this tvswarm.  :meth:`stop`
(also on leaving the ``with``) ends every process group it started: SIGTERM, then
SIGKILL after a grace period (a `dask worker` does not always finish closing on SIGTERM).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import verify

REPO = Path(verify.__file__).resolve().parents[1]
HOST = "127.0.0.1"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _dask() -> list[str]:
    return [sys.executable, "-m", "dask"]


def _exited(pid: int) -> bool:
    """Has ``pid`` (our child) exited?  Does not reap it, so its process-group id stays
    reserved until :meth:`subprocess.Popen.wait`."""
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except ChildProcessError:
        return True


class DaskProcesses:
    def __init__(self, root: str | Path, env: dict | None = None):
        self.root = Path(root)
        self.env = dict(env or {})
        self.port = free_port()
        self.address = f"tcp://{HOST}:{self.port}"
        self.procs: dict[str, subprocess.Popen] = {}
        self._start("scheduler", ["scheduler", "--host", HOST, "--port", str(self.port),
                                  "--no-dashboard"], {})

    # -- processes -------------------------------------------------------------
    def dirs(self, name: str) -> tuple[Path, Path]:
        """(working directory, TMPDIR) of process ``name``."""
        return self.root / name, self.root / name / "tmp"

    def _start(self, name: str, args: list[str], env: dict) -> subprocess.Popen:
        if name in self.procs:
            raise ValueError(f"a process named {name!r} was already started")
        cwd, tmp = self.dirs(name)
        tmp.mkdir(parents=True, exist_ok=True)
        full = {**os.environ, **self.env, **env, "TMPDIR": str(tmp),
                "PYTHONPATH": os.pathsep.join(
                    [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}
        full = {k: v for k, v in full.items() if v is not None}   # env value None: unset
        log = open(cwd / "log.txt", "ab")
        try:
            p = subprocess.Popen([*_dask(), *args], cwd=cwd, env=full, stdout=log,
                                 stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                 start_new_session=True)
        finally:
            log.close()
        self.procs[name] = p
        return p

    def add_worker(self, name: str, env: dict | None = None) -> subprocess.Popen:
        """One single-threaded worker process (no nanny: a SIGKILL really kills it)."""
        cwd, _ = self.dirs(name)
        return self._start(name, ["worker", self.address, "--host", HOST, "--nthreads", "1",
                                  "--nworkers", "1", "--no-nanny", "--no-dashboard",
                                  "--name", name, "--local-directory", str(cwd / "dask"),
                                  "--death-timeout", "60"], env or {})

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        p = self.procs[name]
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            pass
        if sig == signal.SIGKILL:
            p.wait()

    def processing(self, name: str) -> list:
        """Keys of the tasks the scheduler has assigned to worker ``name`` right now."""
        from distributed import Client
        with Client(self.address, timeout=30, set_as_default=False) as c:
            addr = {str(w["name"]): a for a, w in
                    c.scheduler_info(n_workers=-1)["workers"].items()}.get(name)
            return list(c.processing(workers=[addr]).get(addr, [])) if addr else []

    def log(self, name: str) -> str:
        f = self.dirs(name)[0] / "log.txt"
        return f.read_text(errors="replace") if f.exists() else ""

    # -- the scheduler's view --------------------------------------------------
    def worker_names(self, timeout: float = 30.0) -> dict[str, str]:
        """{worker name: address} as the scheduler sees them now."""
        from distributed import Client
        with Client(self.address, timeout=timeout, set_as_default=False) as c:
            info = c.scheduler_info(n_workers=-1)["workers"]
        return {str(w["name"]): addr for addr, w in info.items()}

    def wait_for_workers(self, n: int, timeout: float = 120.0) -> None:
        from distributed import Client
        deadline = time.monotonic() + timeout
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited ({p.returncode}):\n{self.log(name)[-3000:]}")
        with Client(self.address, timeout=max(1.0, deadline - time.monotonic()),
                    set_as_default=False) as c:
            c.wait_for_workers(n, timeout=max(1.0, deadline - time.monotonic()))

    # -- teardown --------------------------------------------------------------
    def stop(self, grace: float = 3.0) -> None:
        order = [k for k in self.procs if k != "scheduler"] + ["scheduler"]
        for name in order:
            p = self.procs.get(name)
            if p is not None and p.returncode is None and not _exited(p.pid):
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + grace
        for name in order:
            p = self.procs.get(name)
            if p is None or p.returncode is not None:
                continue
            while not _exited(p.pid) and time.monotonic() < deadline:
                time.sleep(0.05)
            try:      # the whole group (anything the process started), while the
                os.killpg(p.pid, signal.SIGKILL)   # unreaped leader still holds its id
            except (ProcessLookupError, PermissionError):
                pass
            p.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
