"""A slice of bench/latency.py's corpus (docs/reference/budgets.md):
every command gives its first result on user-like non-quadratic specs, far inside a
generous wall, so this fails only when a bound is lost outright (a check that runs
without end, a process that grows to gigabytes).  The seconds and the worst cases over
the whole corpus live in bench/results.md, written by ``python -m bench.latency``."""

from __future__ import annotations

import pytest

from bench import latency

#: a wall 6x the corpus targets (a loaded 2-core machine), and the memory target itself
WALL = {"derive": 30.0, "simulate": 60.0, "check": 60.0, "compare": 120.0}
RSS_MB = latency.TARGETS["rss_mb"]


@pytest.fixture(scope="module")
def slice_(tmp_path_factory):
    """Two specs of the corpus: a single integrator (m = 1) and a double (m = 2)."""
    tmp = tmp_path_factory.mktemp("latency")
    out = []
    for name, text, meta in latency.corpus(2):
        spec = tmp / f"{name}.toml"
        spec.write_text(text, encoding="utf-8")
        out.append((name, spec, meta))
    return tmp, out


def test_the_corpus_is_user_like(slice_):
    _, specs = slice_
    (_, _, a), (_, _, b) = specs
    assert {a[0], b[0]} == {"single", "double"}
    import re
    for _, spec, (dyn, N, m, atoms) in specs:
        cost = re.search(r'^cost = "(.*)"$', spec.read_text(), re.M).group(1)
        assert re.search(r"\bi\b", cost), cost          # a per-agent coefficient
        assert re.search(r"\b(exp|log|cosh|sqrt)\(|\*\*4", cost), cost   # not quadratic
        assert any(atom in atoms for atom in latency.ATOMS), atoms


#: (corpus index, commands): both dynamics through derive and simulate; compare (3 laws,
#: proofs) on the single integrator, under a 6 s budget, and check on the double, to
#: keep CI short (the full corpus runs every command on every spec: bench.latency)
SLICE = [(0, ("derive", "simulate", "compare")), (1, ("derive", "simulate", "check"))]
COMPARE_BUDGET = 6.0


@pytest.mark.parametrize("k, commands", SLICE, ids=["single", "double"])
def test_every_command_gives_a_first_result_inside_the_wall(slice_, k, commands):
    tmp, specs = slice_
    name, spec, _ = specs[k]
    res = latency.measure(name, spec, tmp / f"out{k}", timeout=max(WALL.values()),
                          commands=commands, compare_budget=COMPARE_BUDGET)
    assert set(res) == set(commands)
    for cmd, t in res.items():
        assert t.seconds is not None, f"{name} {cmd}: {t.note}"
        assert t.seconds <= WALL[cmd], f"{name} {cmd}: {t.seconds:.1f} s > {WALL[cmd]} s"
        assert t.code in (0, 1, 2) or cmd == "check", f"{name} {cmd}: exit {t.code}"
        assert t.rss_mb <= RSS_MB, f"{name} {cmd}: {t.rss_mb:.0f} MB"
