"""The one guarded door for expensive symbolic work (docs/design.md, "Bounded symbolic
work").

Every ``simplify``, ``cancel``, ``expand``, ``factor``, ``together``, ``trigsimp``,
``nsimplify``, polynomial product and interval branch and bound of tvswarm runs through
:func:`guarded` (or one of the wrappers below, which call it), under

* a **deadline**: the call's own ``seconds`` and the command's budget
  (:func:`budget`), whichever ends first;
* a **size limit**, checked before and as the work grows: the input's size in
  expression nodes (``max_nodes``), for ``expand`` the number of terms the expansion
  would have (``max_terms``, counted without expanding), and the process' resident
  memory while the call runs (``max_bytes`` above its start, and :data:`MEMORY_CAP`
  for the whole process), read by a watchdog thread every few milliseconds.

On overrun the work is interrupted and the helper returns an :class:`Unknown` that
says why; the wrappers either return the caller's ``fallback`` (a cheaper sound
answer, e.g. the unsimplified expression) or raise :class:`Undecided`, which the
proof checker reports as "not established (budget)".  No ``MemoryError`` or
traceback reaches the user.

How a running SymPy call is interrupted: SymPy is pure Python, so the watchdog asks
CPython to raise :class:`Overrun` in the calling thread at its next bytecode
(``PyThreadState_SetAsyncExc``, a documented function of CPython's C API; it works in
any thread, unlike ``SIGALRM``).  ``Overrun`` derives from ``BaseException`` so that
SymPy's own ``except Exception`` blocks do not swallow it, and it never leaves
:func:`guarded`.  Work inside a long C call (e.g. one big-integer product) is
interrupted when that call returns.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable

import sympy as sp

__all__ = ["Unknown", "Undecided", "SizeExceeded", "guarded", "budget", "exempt", "remaining",
           "exhausted", "checkpoint", "unknown_count", "simplify", "cancel", "expand", "factor", "together",
           "trigsimp", "nsimplify", "factor_terms", "is_unknown", "DEFAULT_SECONDS",
           "DEFAULT_MAX_NODES", "DEFAULT_MAX_TERMS", "DEFAULT_MAX_BYTES", "MEMORY_CAP"]

#: a single guarded call's own deadline (s) unless it says otherwise
DEFAULT_SECONDS = float(os.environ.get("TVSWARM_GUARD_SECONDS", "5"))
#: largest input (expression nodes) a guarded call starts on
DEFAULT_MAX_NODES = 200_000
#: largest number of terms an expansion may produce
DEFAULT_MAX_TERMS = 20_000
#: memory a single guarded call may add to the process (bytes)
DEFAULT_MAX_BYTES = 1 << 30
#: resident memory of the whole process beyond which every guarded call stops (bytes)
MEMORY_CAP = int(float(os.environ.get("TVSWARM_MEMORY_CAP", str(1.75 * (1 << 30)))))
_TICK = 0.005
_RESEND = 1.0


@dataclass(frozen=True)
class Unknown:
    """A guarded call that did not finish: ``op`` ("simplify", ...) and why
    ("deadline 5 s", "command budget exhausted", "size: ...", "memory: ...")."""
    op: str
    reason: str

    def __bool__(self) -> bool:          # an Unknown is never a usable answer
        return False

    def __str__(self) -> str:
        return f"{self.op}: not established ({self.reason})"

    @property
    def budget(self) -> bool:
        """True when it was the time or memory budget (not a size refusal)."""
        return not self.reason.startswith("size")


class Undecided(Exception):
    """Raised by the wrappers when a guarded call has no fallback; carries the
    :class:`Unknown`.  Callers without a cheaper method let it reach the step's
    runner, which reports "not established (budget)"."""

    def __init__(self, unknown: Unknown):
        super().__init__(str(unknown))
        self.unknown = unknown


class SizeExceeded(Exception):
    """Raised by tvswarm's own loops (e.g. a polynomial product counting its terms as
    it grows) when they pass their size limit; :func:`guarded` turns it into an
    :class:`Unknown`."""


class Overrun(BaseException):
    """Raised asynchronously in a guarded call's thread by the watchdog."""


def is_unknown(x) -> bool:
    return isinstance(x, Unknown)


_UNKNOWNS = [0]


def _unknown(op: str, reason: str) -> Unknown:
    _UNKNOWNS[0] += 1                      # under the GIL; only ever compared for change
    return Unknown(op, reason)


def unknown_count() -> int:
    """How many Unknowns guarded calls have returned in this process so far: a result
    computed while it changed may be cut short by a budget (caches must not keep it)."""
    return _UNKNOWNS[0]


# ---------------------------------------------------------------------------
# the command's budget (process-wide)
# ---------------------------------------------------------------------------

_BUDGET_LOCK = threading.Lock()
_DEADLINES: list[float] = []        # absolute time.monotonic() deadlines, nested


@contextlib.contextmanager
def budget(seconds: float | None):
    """The command's budget for every guarded call in the process (any thread) while
    the block runs; ``None`` or 0: no limit.  Nested budgets: the earliest deadline
    holds."""
    if not seconds:
        yield
        return
    end = time.monotonic() + float(seconds)
    with _BUDGET_LOCK:
        _DEADLINES.append(end)
    try:
        yield
    finally:
        with _BUDGET_LOCK:
            _DEADLINES.remove(end)


_EXEMPT = threading.local()


@contextlib.contextmanager
def exempt():
    """Guarded calls of the current thread ignore the command's budget while the block
    runs (their own deadline, size and memory limits still hold): for the command's
    main output (the derivation, the C, the run), which a budget for the checks must
    not stop."""
    before = getattr(_EXEMPT, "on", False)
    _EXEMPT.on = True
    try:
        yield
    finally:
        _EXEMPT.on = before


def _command_deadline() -> float | None:
    if getattr(_EXEMPT, "on", False):
        return None
    with _BUDGET_LOCK:
        return min(_DEADLINES) if _DEADLINES else None


def remaining() -> float | None:
    """Seconds left in the command's budget (None: no budget)."""
    end = _command_deadline()
    return None if end is None else max(0.0, end - time.monotonic())


def exhausted() -> bool:
    r = remaining()
    return r is not None and r <= 0.0


def checkpoint(what: str = "work") -> None:
    """For tvswarm's own long loops (branch and bound, sampling): raise
    :class:`Undecided` when the command's budget is exhausted."""
    if exhausted():
        raise Undecided(_unknown(what, "command budget exhausted"))


# ---------------------------------------------------------------------------
# the watchdog
# ---------------------------------------------------------------------------

@dataclass
class _Call:
    tid: int
    op: str
    deadline: float
    deadline_reason: str
    rss_limit: float
    fired: str = ""                    # the reason, once the watchdog fired
    sent: float = 0.0                  # when the interrupt was last sent
    delivered: bool = False            # a guarded frame of the thread has caught it


_LOCK = threading.Lock()
_ACTIVE: dict[int, list[_Call]] = {}   # thread id -> its guarded calls, outermost first
_WATCHDOG: threading.Thread | None = None
_WAKE = threading.Event()


def _rss() -> float:
    """Resident memory of the process (bytes), or 0 where it cannot be read."""
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        try:
            import psutil
            return float(psutil.Process().memory_info().rss)
        except Exception:          # noqa: BLE001 - no reading: no memory wall
            return 0.0


try:
    _PAGE = os.sysconf("SC_PAGE_SIZE")
except (ValueError, OSError, AttributeError):
    _PAGE = 4096

# two prototypes of the same C function: with an exception type, and with NULL (clear)
_SET_ASYNC_EXC = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_ulong, ctypes.py_object)(
    ("PyThreadState_SetAsyncExc", ctypes.pythonapi))
_CLEAR_ASYNC_EXC = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_ulong, ctypes.c_void_p)(
    ("PyThreadState_SetAsyncExc", ctypes.pythonapi))


def _interrupt(tid: int) -> None:
    _SET_ASYNC_EXC(tid, Overrun)


def _clear_pending(tid: int) -> None:
    _CLEAR_ASYNC_EXC(tid, None)


def _watch() -> None:
    while True:
        _WAKE.wait(_TICK)
        _WAKE.clear()
        with _LOCK:
            if not _ACTIVE:
                continue
            now = time.monotonic()
            rss = _rss()
            for tid, calls in _ACTIVE.items():
                for call in calls:
                    reason = ""
                    if now >= call.deadline:
                        reason = call.deadline_reason
                    elif rss and rss >= call.rss_limit:
                        reason = (f"memory: the process grew to {rss / 2**20:.0f} MB "
                                  f"(limit {call.rss_limit / 2**20:.0f} MB)")
                    if reason:
                        call.fired = call.fired or reason
                # one interrupt per overrun: a pending one is delivered when the thread
                # next runs bytecode.  It is sent again only if a second has passed and
                # no guarded frame caught it (some code swallowed it).
                due = [c for c in calls if c.fired and not c.delivered and now - c.sent >= _RESEND]
                if due:
                    for c in due:
                        c.sent = now
                    _interrupt(tid)


def _ensure_watchdog() -> None:
    global _WATCHDOG
    if _WATCHDOG is None or not _WATCHDOG.is_alive():
        _WATCHDOG = threading.Thread(target=_watch, name="tvswarm-guard", daemon=True)
        _WATCHDOG.start()


def _register(op: str, seconds: float | None, max_bytes: float | None) -> _Call:
    now = time.monotonic()
    own = now + (DEFAULT_SECONDS if seconds is None else float(seconds))
    cmd = _command_deadline()
    if cmd is not None and cmd < own:
        deadline, why = cmd, "command budget exhausted"
    else:
        deadline, why = own, f"deadline {own - now:g} s"
    rss = _rss()
    grow = DEFAULT_MAX_BYTES if max_bytes is None else float(max_bytes)
    # a process already near the cap still gets 64 MB of room for the call
    limit = max(min(MEMORY_CAP, rss + grow), rss + min(grow, 64 * 2**20)) if rss else math.inf
    call = _Call(threading.get_ident(), op, deadline, why, limit)
    with _LOCK:
        _ACTIVE.setdefault(call.tid, []).append(call)
    _ensure_watchdog()
    return call


def _unregister(call: _Call) -> bool:
    """Take ``call`` off the watchdog's list; True when an interrupt was sent for it and
    has not been delivered yet (the caller then lets it land, :func:`_drain`)."""
    with _LOCK:
        calls = _ACTIVE.get(call.tid, [])
        if call in calls:
            calls.remove(call)
        if not calls:
            _ACTIVE.pop(call.tid, None)
        return bool(call.sent) and not call.delivered


def _drain(call: _Call) -> None:
    """Run bytecode until the interrupt sent for ``call`` lands (CPython delivers a
    pending asynchronous exception within a few bytecodes), so none is left to land in
    the caller's code.  Clearing it with ``PyThreadState_SetAsyncExc(tid, NULL)`` instead
    would leave the interpreter's "async exception pending" flag set, and every thread
    would then run the slow path of the eval loop from there on; that is done only if the
    interrupt did not land within a second (it always does in pure Python)."""
    end = time.monotonic() + 1.0
    while not call.delivered and time.monotonic() < end:
        pass
    if not call.delivered:             # pragma: no cover - see the docstring
        _clear_pending(call.tid)


def _nodes_over(e, limit: int) -> bool:
    """True when ``e`` has more than ``limit`` nodes (stops counting there)."""
    if not isinstance(e, sp.Basic):
        if isinstance(e, (list, tuple)):
            return sum(1 for _ in e) > limit or any(_nodes_over(x, limit) for x in e)
        return False
    n = 0
    for _ in sp.preorder_traversal(e):
        n += 1
        if n > limit:
            return True
    return False


_RUNNING, _INTERRUPTED = object(), object()


def guarded(fn: Callable, *args, op: str, seconds: float | None = None,
            max_nodes: int | None = DEFAULT_MAX_NODES, max_bytes: float | None = None,
            **kwargs) -> Any:
    """``fn(*args, **kwargs)`` under a deadline and size limit; its value, or an
    :class:`Unknown` on overrun.  ``max_nodes`` bounds the first argument's size
    (None: unchecked); ``seconds`` is the call's own deadline (default
    :data:`DEFAULT_SECONDS`), ``max_bytes`` the memory it may add (default
    :data:`DEFAULT_MAX_BYTES`), both within the command's :func:`budget` and
    :data:`MEMORY_CAP`."""
    if exhausted():
        return _unknown(op, "command budget exhausted")
    if max_nodes is not None and args and _nodes_over(args[0], max_nodes):
        return _unknown(op, f"size: the input has more than {max_nodes} nodes")
    call = _register(op, seconds, max_bytes)
    box = [_RUNNING]
    pending = True
    while True:
        # An interrupt can land at any bytecode until it is delivered or the call is
        # off the watchdog's list, so the whole exit path is inside the loop: the
        # call's own value is kept once set.
        try:
            if box[0] is _RUNNING:
                box[0] = _call(fn, args, kwargs, op)
            if pending:
                pending = _unregister(call)
            if pending:
                _drain(call)
            break
        except Overrun:
            call.delivered = True
            _caught(call.tid)
            if box[0] is _RUNNING:
                box[0] = _INTERRUPTED
    if box[0] is _INTERRUPTED:
        if not call.fired:                 # an outer guarded call's overrun: its own
            raise Overrun()
        return _unknown(op, call.fired)
    return box[0]


def _caught(tid: int) -> None:
    for c in _ACTIVE.get(tid, ()):
        if c.fired:
            c.delivered = True


def _call(fn, args, kwargs, op):
    try:
        return fn(*args, **kwargs)
    except SizeExceeded as exc:
        return _unknown(op, f"size: {exc}")
    except Undecided as exc:
        return exc.unknown
    except MemoryError:
        return _unknown(op, "memory: the allocator refused")


_RAISE = object()


def _strict(op: str, value, fallback):
    if isinstance(value, Unknown):
        if fallback is _RAISE:
            raise Undecided(value)
        if callable(fallback) and not isinstance(fallback, (sp.Basic, sp.MatrixBase)):
            return fallback(value)
        return fallback
    return value


# ---------------------------------------------------------------------------
# the wrappers (the only callers of these SymPy functions in tvswarm)
# ---------------------------------------------------------------------------

def _term_estimate(e, limit: int) -> int:
    """An upper bound on the number of terms of ``expand(e)`` (capped just above
    ``limit``), without expanding."""
    cap = limit + 1
    if isinstance(e, sp.MatrixBase):
        return min(cap, sum(_term_estimate(x, limit) for x in e))
    if not isinstance(e, sp.Basic) or e.is_Atom:
        return 1
    if e.is_Add:
        return min(cap, sum(_term_estimate(a, limit) for a in e.args))
    if e.is_Mul:
        n = 1
        for a in e.args:
            n = min(cap, n * _term_estimate(a, limit))
        return n
    if e.is_Pow and e.exp.is_Integer and e.exp > 0:
        k = _term_estimate(e.base, limit)
        n = int(e.exp)
        if k == 1:
            return 1
        try:
            return min(cap, math.comb(k + n - 1, n))
        except (OverflowError, ValueError):
            return cap
    return 1


def expand(e, *, fallback=_RAISE, seconds=None, max_terms: int = DEFAULT_MAX_TERMS, **hints):
    """``sp.expand(e, **hints)`` (or ``e.expand(**hints)`` for a matrix), guarded;
    refused before it starts when the expansion would have more than ``max_terms``
    terms."""
    if max_terms is not None and _term_estimate(e, max_terms) > max_terms:
        value: Any = _unknown("expand", f"size: the expansion would have more than {max_terms} terms")
    else:
        value = guarded(_expand, e, hints, op="expand", seconds=seconds)
    return _strict("expand", value, fallback)


def _expand(e, hints):
    return e.expand(**hints) if isinstance(e, sp.MatrixBase) else sp.expand(e, **hints)


def _op(name: str, fn: Callable) -> Callable:
    def wrapper(e, *args, fallback=_RAISE, seconds=None, **kwargs):
        value = guarded(fn, e, *args, op=name, seconds=seconds, **kwargs)
        return _strict(name, value, fallback)
    wrapper.__name__ = name
    wrapper.__doc__ = (f"``sympy.{name}`` under :func:`guarded`.  On overrun: ``fallback`` "
                       f"(a value, or a function of the :class:`Unknown`), else raise "
                       f":class:`Undecided`.")
    return wrapper


simplify = _op("simplify", sp.simplify)
cancel = _op("cancel", sp.cancel)
factor = _op("factor", sp.factor)
together = _op("together", sp.together)
trigsimp = _op("trigsimp", sp.trigsimp)
nsimplify = _op("nsimplify", sp.nsimplify)
factor_terms = _op("factor_terms", sp.factor_terms)
