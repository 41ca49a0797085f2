"""First-result latency (issue 15 goal 5) without timings: the harness build in two
compiler processes and its object cache, the C compiling while the assumption checks
run, the result printed before the slow work.  The seconds live in bench/checks.py."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from common import spec_text
from symbolic.spec import parse_spec
from verify.cli import main
from verify.sim.harness import build as hb
from verify.sim.harness import load_harness
from verify.sim.pipeline import UndefinedControllerError, run_spec

ROOT = Path(__file__).resolve().parents[1]
HAND = ROOT / "tests" / "data" / "handwritten"


def _gen(tmp_path: Path, folder: str, edit: str = "") -> Path:
    gen = tmp_path / folder
    gen.mkdir()
    shutil.copy(HAND / "paper_single.h", gen)
    (gen / "paper_single.c").write_text((HAND / "paper_single.c").read_text() + edit)
    return gen


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TVSWARM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "objects"


def test_objects_are_shared_between_build_folders(tmp_path, cache):
    gen = _gen(tmp_path, "gen")
    first = hb.start_build(gen, "paper_single", tmp_path / "b1")
    assert len(first._jobs) == 2                   # sim.c and the controller, side by side
    so1 = first.result()
    assert sorted(p.parent for p in first.objects) == [cache, cache]
    assert all(p.is_file() for p in first.objects)
    # another output folder of the same sources: no compiler runs, the objects are linked
    second = hb.start_build(gen, "paper_single", tmp_path / "b2")
    assert second._jobs == [] and second.objects == first.objects
    so2 = second.result()
    assert so2.parent == (tmp_path / "b2").resolve() and so2.name == so1.name
    lib = load_harness(so2, "paper_single")
    assert (lib.N, lib.m, lib.alpha, lib.beta) == (6, 2, 2.0, 5.0)


def test_a_changed_controller_recompiles_only_itself(tmp_path, cache):
    a = hb.start_build(_gen(tmp_path, "a"), "paper_single", tmp_path / "build")
    a.result()
    b = hb.start_build(_gen(tmp_path, "b", "\n/* edit */\n"), "paper_single", tmp_path / "build")
    assert b.objects[0] == a.objects[0]            # sim.c: same header, same flags
    assert b.objects[1] != a.objects[1]
    assert [job[3] for job in b._jobs] == [b.objects[1]]
    assert b.result() != a.result()
    # flags and defines are part of both keys
    c = hb.start_build(_gen(tmp_path, "c"), "paper_single", tmp_path / "build",
                       defines=("TVS_LAW",))
    assert set(c.objects).isdisjoint(a.objects)
    c.cancel()


def test_a_header_changed_in_its_comments_keeps_the_sim_object(tmp_path, cache):
    """The generated header quotes the cost in a comment: editing the cost changes the
    header's bytes, not what sim.c compiles (the preprocessed key)."""
    a = hb.start_build(_gen(tmp_path, "a"), "paper_single", tmp_path / "build")
    a.result()
    gen = _gen(tmp_path, "b")
    (gen / "paper_single.h").write_text((gen / "paper_single.h").read_text()
                                        + "\n/* f_i = an edited cost */\n")
    b = hb.start_build(gen, "paper_single", tmp_path / "build")
    assert b.objects[0] != a.objects[0]            # another header: another direct key
    assert [job[3] for job in b._jobs] == [b.objects[1]]   # but sim.c is not compiled
    assert b.objects[0].read_bytes() == a.objects[0].read_bytes()
    assert load_harness(b.result(), "paper_single").N == 6
    # a header change that sim.c does see is compiled
    (gen / "paper_single.h").write_text((gen / "paper_single.h").read_text()
                                        + "\nenum { paper_single_EXTRA = 1 };\n")
    c = hb.start_build(gen, "paper_single", tmp_path / "build")
    assert sorted(job[3] for job in c._jobs) == sorted(c.objects)
    c.cancel()


def test_cancel_stops_the_compilers_and_caches_nothing(tmp_path, cache):
    build = hb.start_build(_gen(tmp_path, "gen"), "paper_single", tmp_path / "build")
    procs = [job[0] for job in build._jobs]
    build.cancel()
    assert all(p.returncode is not None for p in procs)
    assert not any(p.is_file() for p in build.objects)
    assert list(cache.glob("*")) == [] and not build.out.exists()


def test_without_a_disk_cache_the_objects_stay_in_the_build_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("TVSWARM_CACHE", "off")
    build = hb.start_build(_gen(tmp_path, "gen"), "paper_single", tmp_path / "build")
    build.result()
    assert {p.parent for p in build.objects} == {(tmp_path / "build").resolve()}


def test_prune_keeps_the_most_recent_objects(tmp_path, monkeypatch):
    import os
    monkeypatch.setattr(hb, "MAX_OBJECTS", 3)
    names = [f"o{k}-{k:024x}.o" for k in range(5)]
    for k, name in enumerate(names):
        f = tmp_path / name
        f.write_bytes(b"")
        os.utime(f, ns=(k * 10**9, k * 10**9))
    (tmp_path / "keep.so").write_bytes(b"")
    (tmp_path / "user.o").write_bytes(b"")   # not named as tvswarm names its objects
    os.utime(tmp_path / "user.o", ns=(0, 0))
    hb._prune(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.so", *names[2:], "user.o"]


POLE = spec_text(name="pole", dynamics="single", agents=3, state=["x", "y"],
                 cost="(x - 1/(t - 5))**2 + y**2", alpha=2.0, beta=5.0, tau=1.0, radius=5.0,
                 spacing=0.5, t_end=10.0, dt=1.0e-3)


def test_refused_by_the_checks_leaves_no_generated_file(tmp_path, monkeypatch):
    """g_i(t) with a pole on the horizon is found by the assumption checks, which run
    while the C compiles and runs: the refusal still leaves nothing generated behind.  (A cold
    assumption cache, on disk and in this process: with a warm one the refusal comes
    before any C is generated, which another test of the same session may have caused.)"""
    from symbolic import check_cache
    monkeypatch.setenv("TVSWARM_CACHE", str(tmp_path / "cache"))
    check_cache.clear_memory()
    out, logs = tmp_path / "run", []
    with pytest.raises(UndefinedControllerError, match="pole at t = 5"):
        run_spec(parse_spec(POLE), out, log=logs.append)
    assert any("while the assumptions are checked" in m for m in logs)   # generated,
    assert not any("[pole] warning" in m for m in logs)                  # then refused
    assert not (out / "c").exists()
    assert [p for p in out.rglob("*") if p.is_file() and p.suffix != ".o"] == []


SHORT = ["--t-end", "0.3", "--dt", "1e-3"]


def test_simulate_prints_the_metrics_before_the_plots(tmp_path, capsys, monkeypatch):
    import verify.cli.simulate as sim
    seen = []
    real = sim.plot_result

    def plot(r):
        seen.append(capsys.readouterr().out)
        return real(r)
    monkeypatch.setattr(sim, "plot_result", plot)
    code = main(["simulate", str(ROOT / "examples/paper_single.toml"), "--out",
                 str(tmp_path / "run"), *SHORT])
    assert code == 0 and len(seen) == 1
    assert seen[0].splitlines()[0].split()[:2] == ["spec", "status"]
    assert "paper_single  ok" in seen[0]
    rest = capsys.readouterr().out
    assert "spec  " not in rest and "metrics: " in rest       # the table is printed once
    assert (tmp_path / "run" / "trajectories.png").exists()


def test_check_prints_the_assumption_verdicts_first(capsys):
    code = main(["check", str(ROOT / "examples/paper_single.toml"), "--no-simulate",
                 "--report-only", "--budget", "120"])
    err = capsys.readouterr().err.splitlines()
    line = next(k for k, l in enumerate(err) if "] assumptions: " in l)
    assert code == 0 and line < next(k for k, l in enumerate(err) if "check [1]" in l)
    assert err[line].endswith("Theorem theoremswarm applies")
    assert " 0 FAIL, 0 unknown" in err[line]
