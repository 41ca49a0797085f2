"""``--run-timeout``: each run of a batch in a forked child process, stopped when it
takes longer than the timeout.

A simulation is a call into C through ctypes, which no Python thread can interrupt;
only a process can be stopped.  :func:`run_isolated` forks one child per batch (the
child inherits the worker's derived problem and loaded library, so a fork costs
milliseconds, not a new derivation), which runs the batch's items one after the other
and sends each row back through a pipe.  The parent waits at most ``timeout`` seconds
for each row.  When the wait runs out it kills the child (SIGKILL), records that run
with status ``timeout`` and its reason, and forks a new child for the rest of the
batch.  A child that dies on its own (a crash in C, e.g. SIGSEGV) costs only its
current run, recorded with status ``error`` and the signal.  POSIX only (``os.fork``).
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import time
import warnings
from typing import Callable, Sequence

STATUS_TIMEOUT = "timeout"
_LEN = struct.Struct("!Q")


def _send(fd: int, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    data = _LEN.pack(len(data)) + data
    while data:
        n = os.write(fd, data)
        data = data[n:]


class _Reader:
    """Length-prefixed pickles from a pipe, each awaited until a deadline."""

    def __init__(self, fd: int):
        self.fd, self.buf = fd, b""

    def _fill(self, need: int, deadline: float) -> str:
        while len(self.buf) < need:
            left = deadline - time.monotonic()
            if left <= 0:
                return "timeout"
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                return "timeout"
            chunk = os.read(self.fd, 1 << 16)
            if not chunk:
                return "eof"
            self.buf += chunk
        return "ok"

    def next(self, deadline: float):
        """("ok", obj), ("timeout", None) or ("eof", None)."""
        state = self._fill(_LEN.size, deadline)
        if state != "ok":
            return state, None
        (n,) = _LEN.unpack(self.buf[:_LEN.size])
        state = self._fill(_LEN.size + n, deadline)
        if state != "ok":
            return state, None
        obj = pickle.loads(self.buf[_LEN.size:_LEN.size + n])
        self.buf = self.buf[_LEN.size + n:]
        return "ok", obj


def _child(items, run_one, wfd: int) -> None:
    try:
        for item in items:
            _send(wfd, run_one(*item))
    finally:
        os._exit(0)


def _reap(pid: int, kill: bool) -> int:
    if kill:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _, status = os.waitpid(pid, 0)
    return status


def _death(status: int) -> str:
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            return f"killed by {signal.Signals(sig).name}"
        except ValueError:
            return f"killed by signal {sig}"
    return f"exited with code {os.WEXITSTATUS(status)}"


def run_isolated(items: Sequence[tuple], run_one: Callable[..., dict], timeout: float,
                 failed: Callable[[tuple, str, str, float], dict]) -> list[dict]:
    """``[run_one(*item) for item in items]``, each in a child process stopped after
    ``timeout`` seconds.  ``failed(item, status, reason, seconds)`` makes the row of a run
    that timed out (status ``timeout``) or whose process died (status ``error``)."""
    if not hasattr(os, "fork"):
        raise RuntimeError("--run-timeout needs os.fork (a POSIX worker)")
    rows: list[dict] = []
    i = 0
    while i < len(items):
        rfd, wfd = os.pipe()
        with warnings.catch_warnings():      # Python >= 3.12 warns about fork + threads
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:                         # child: never returns
            os.close(rfd)
            _child(items[i:], run_one, wfd)
        os.close(wfd)
        reader, killed, status = _Reader(rfd), False, None
        try:
            while i < len(items):
                start = time.monotonic()
                state, row = reader.next(start + timeout)
                if state == "ok":
                    rows.append(row)
                    i += 1
                    continue
                took = time.monotonic() - start
                if state == "timeout":
                    killed = True
                    rows.append(failed(items[i], STATUS_TIMEOUT,
                                       f"stopped after the --run-timeout of {timeout:g} s", took))
                else:
                    status = _reap(pid, False)
                    rows.append(failed(items[i], "error",
                                       f"the run's process {_death(status)}", took))
                i += 1
                break
        finally:
            os.close(rfd)
            if status is None:
                _reap(pid, killed or i < len(items))
    return rows
