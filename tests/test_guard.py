"""symbolic.guard: the one door for expensive symbolic work stops what overruns its
deadline, the command's budget or its memory, and returns an Unknown that says why."""

from __future__ import annotations

import threading
import time

import pytest
import sympy as sp

from symbolic import guard

X, Y, Z = sp.symbols("x y z")


def _spin(limit: float = 60.0) -> str:
    """Pure-Python work that ends by itself only after ``limit`` seconds."""
    end = time.monotonic() + limit
    n = 0
    while time.monotonic() < end:
        n += 1
    return "finished"


def test_deadline_stops_pure_python_work():
    r = guard.guarded(_spin, op="spin", seconds=0.2)
    assert isinstance(r, guard.Unknown) and not r
    assert r.op == "spin" and r.reason.startswith("deadline") and r.budget
    assert "not established" in str(r)


def test_fast_work_returns_its_value_and_leaves_no_interrupt_behind():
    for _ in range(300):                           # many calls that end near their deadline
        r = guard.guarded(sum, range(2000), op="sum", seconds=0.001)
        assert r == 1999000 or isinstance(r, guard.Unknown), r   # never an escaped interrupt
    assert guard.guarded(sp.expand, (X + 1) ** 2, op="expand") == X**2 + 2 * X + 1
    assert _spin(0.05) == "finished"               # no stray Overrun lands afterwards


def test_deadline_works_in_any_thread():
    out = []
    th = threading.Thread(target=lambda: out.append(guard.guarded(_spin, op="spin", seconds=0.2)))
    th.start()
    th.join(120)
    assert not th.is_alive() and isinstance(out[0], guard.Unknown)


def test_command_budget_bounds_every_call_and_ends_with_the_block():
    with guard.budget(0.2):
        r = guard.guarded(_spin, op="spin", seconds=600)
        assert isinstance(r, guard.Unknown) and r.reason == "command budget exhausted"
        assert guard.exhausted()
        with pytest.raises(guard.Undecided, match="command budget"):
            guard.checkpoint("loop")
        assert isinstance(guard.guarded(sum, [1], op="sum"), guard.Unknown)
    assert not guard.exhausted() and guard.remaining() is None
    assert guard.guarded(sum, [1, 2], op="sum") == 3


def test_memory_growth_is_a_wall():
    def hog():
        keep = []
        for _ in range(20_000):                    # 20 GB if nothing stops it
            keep.append(bytearray(1 << 20))
        return "finished"
    r = guard.guarded(hog, op="hog", max_bytes=100 * 2**20)
    assert isinstance(r, guard.Unknown) and r.reason.startswith("memory"), r


def test_nested_calls_report_the_one_that_overran():
    inner = []

    def outer():
        inner.append(guard.guarded(_spin, op="inner", seconds=600))
        return "outer finished"
    r = guard.guarded(outer, op="outer", seconds=0.2)
    assert isinstance(r, guard.Unknown) and r.op == "outer"
    assert inner == []                             # the inner call did not swallow it


def test_expand_refuses_a_huge_expansion_before_starting():
    e = (X + Y + Z + 1) ** 400                     # about 11 million terms
    r = guard.guarded(lambda: guard.expand(e), op="outer", seconds=30)
    assert isinstance(r, guard.Unknown) and r.reason.startswith("size"), r
    assert guard.expand(e, fallback=None) is None
    assert guard.expand((X + Y) ** 2) == X**2 + 2 * X * Y + Y**2
    assert guard.expand(sp.Matrix([(X + 1) ** 2])) == sp.Matrix([X**2 + 2 * X + 1])


def test_wrappers_fall_back_or_raise():
    slow = sum(sp.sin(X * k + Y) ** k / (1 + sp.exp(k * Z)) for k in range(1, 14))
    assert guard.simplify(slow, seconds=0.05, fallback=slow) is slow
    assert guard.simplify(slow, seconds=0.05, fallback=lambda u: u.reason).startswith("deadline")
    with pytest.raises(guard.Undecided) as err:
        guard.simplify(slow, seconds=0.05)
    assert err.value.unknown.op == "simplify"
    assert guard.simplify(sp.sin(X) ** 2 + sp.cos(X) ** 2) == 1
    assert guard.cancel((X**2 - 1) / (X - 1)) == X + 1
    assert guard.factor(X**2 - 1) == (X - 1) * (X + 1)


def test_size_exceeded_from_own_loops_is_an_unknown():
    def grow():
        raise guard.SizeExceeded("the product has more than 10 terms")
    r = guard.guarded(grow, op="p_mul")
    assert isinstance(r, guard.Unknown) and r.reason == "size: the product has more than 10 terms"
    assert not r.budget


def test_input_size_is_checked_first():
    big = sp.Add(*sp.symbols("a0:300"))
    r = guard.guarded(sp.simplify, big, op="simplify", max_nodes=100)
    assert isinstance(r, guard.Unknown) and "more than 100 nodes" in r.reason


def test_exempt_threads_ignore_the_command_budget_only():
    with guard.budget(0.05):
        time.sleep(0.1)
        assert isinstance(guard.guarded(sum, [1], op="sum"), guard.Unknown)
        with guard.exempt():
            assert not guard.exhausted()
            assert guard.guarded(sum, [1, 2], op="sum") == 3
            r = guard.guarded(_spin, op="spin", seconds=0.2)     # its own deadline holds
            assert isinstance(r, guard.Unknown) and r.reason.startswith("deadline")
        assert guard.exhausted()


def test_no_interpreter_state_is_left_behind():
    """After guarded calls (finished, stopped, nested) the interpreter runs normally:
    clearing a pending interrupt with PyThreadState_SetAsyncExc(tid, NULL) used to leave
    CPython's "async exception pending" flag set, and Hypothesis' ``find`` then never
    returned.  Run in a fresh interpreter, with a wall clock far above its second."""
    import subprocess
    import sys
    code = "\n".join([
        "import time",
        "from hypothesis import find, strategies as st",
        "from symbolic import guard",
        "def spin(s):",
        "    end = time.monotonic() + s",
        "    while time.monotonic() < end: pass",
        "    return 'done'",
        "for _ in range(50): assert guard.guarded(sum, [1, 2], op='sum') == 3",
        "assert isinstance(guard.guarded(spin, 60, op='spin', seconds=0.1), guard.Unknown)",
        "assert isinstance(guard.guarded(lambda: guard.guarded(spin, 60, op='in', seconds=60),",
        "                                op='out', seconds=0.1), guard.Unknown)",
        "for _ in range(100): guard.guarded(spin, 0.002, op='near', seconds=0.002)",
        "assert find(st.integers(3, 9), lambda n: True) == 3",
        "assert spin(0.05) == 'done'",
        "print('ok')",
    ])
    import os
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
