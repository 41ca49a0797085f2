"""Nothing lost (issue 8): outputs are written into a temporary sibling directory and
swapped in at the end; an interrupted run (exception, SIGINT, SIGTERM, SIGKILL) leaves
the previous files intact, and a non-empty output directory is only replaced with
--force (build caches excepted)."""

from __future__ import annotations

import fcntl
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import codegen.atomic as atomic
from codegen.atomic import (MANIFEST, ForeignFiles, OutputError, OutputExists, atomic_output,
                            read_manifest, temp_paths)
from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
SINGLE = ROOT / "examples" / "paper_single.toml"
DOUBLE = ROOT / "examples" / "paper_double.toml"


def snapshot(d: Path) -> dict[str, bytes]:
    """The files of ``d`` (the manifest aside: tests of it read it directly)."""
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*"))
            if p.is_file() and p.name != MANIFEST}


def leftovers(target: Path) -> list[str]:
    return sorted(p.name for p in target.parent.iterdir() if p.name.startswith(f".{target.name}."))


def previous(target: Path) -> dict[str, bytes]:
    """A previous output written by tvswarm (so its manifest lists the files)."""
    with atomic_output(target) as tmp:
        (tmp / "sub").mkdir(parents=True)
        (tmp / "a.txt").write_text("old a")
        (tmp / "sub" / "b.txt").write_text("old b")
    return snapshot(target)


# ---------------------------------------------------------------------------
# the context manager
# ---------------------------------------------------------------------------


def test_success_swaps_in_exactly_the_new_tree(tmp_path):
    target = tmp_path / "out"
    previous(target)
    with atomic_output(target, force=True) as tmp:
        assert tmp.parent == target.parent and tmp != target
        (tmp / "new.txt").write_text("new")
        assert snapshot(target)["a.txt"] == b"old a"     # old tree untouched until the end
    assert snapshot(target) == {"new.txt": b"new"}
    assert leftovers(target) == []


def test_manifest_lists_what_tvswarm_wrote(tmp_path):
    target = tmp_path / "out"
    previous(target)
    assert read_manifest(target) == {"a.txt", "sub/b.txt"}
    with atomic_output(target, force=True) as tmp:
        (tmp / "new.txt").write_text("new")
    assert read_manifest(target) == {"new.txt"}


def test_force_never_deletes_a_file_tvswarm_did_not_write(tmp_path):
    """--force replaces tvswarm's files only: a user's own file (at the top or in a
    sub-directory) makes it refuse, naming the file, and nothing changes."""
    target = tmp_path / "out"
    previous(target)
    (target / "main.c").write_text("int main(void) { return 0; }")
    (target / "sub" / "notes.txt").write_text("mine")
    before = snapshot(target)
    with pytest.raises(ForeignFiles) as err:
        with atomic_output(target, force=True):
            pytest.fail("must not start")
    assert err.value.files == ("main.c", "sub/notes.txt")
    assert "main.c, sub/notes.txt" in str(err.value) and "--force replaces only files" in str(err.value)
    assert snapshot(target) == before and leftovers(target) == []


def test_force_refuses_a_directory_without_manifest(tmp_path):
    target = tmp_path / "mine"
    target.mkdir()
    (target / "report.md").write_text("my own notes")
    with pytest.raises(ForeignFiles, match="it has no tvswarm manifest.*report.md"):
        with atomic_output(target, force=True):
            pass
    assert (target / "report.md").read_text() == "my own notes"


def test_missing_target_is_created(tmp_path):
    target = tmp_path / "deep" / "out"
    with atomic_output(target) as tmp:
        (tmp / "f").write_text("x")
    assert snapshot(target) == {"f": b"x"} and leftovers(target) == []


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt(), SystemExit(3)])
def test_failure_midway_keeps_the_previous_tree(tmp_path, exc):
    target = tmp_path / "out"
    before = previous(target)
    with pytest.raises(type(exc)):
        with atomic_output(target, force=True) as tmp:
            (tmp / "a.txt").write_text("half-written")
            raise exc
    assert snapshot(target) == before and leftovers(target) == []


def test_non_empty_needs_force_with_exact_message(tmp_path):
    target = tmp_path / "out"
    before = previous(target)
    with pytest.raises(OutputExists) as err:
        with atomic_output(target):
            pytest.fail("must not start")
    assert str(err.value) == (f"{target}: exists and is not empty; pass --force to replace "
                              f"its contents")
    with pytest.raises(OutputExists, match="pass -f to"):
        with atomic_output(target, flag="-f"):
            pass
    assert snapshot(target) == before and leftovers(target) == []


def test_empty_dir_and_build_caches_need_no_force_and_caches_are_kept(tmp_path):
    target = tmp_path / "out"
    (target / "build").mkdir(parents=True)
    (target / "build" / "libtvsim_x-0123.so").write_bytes(b"\x7fELF")
    (target / "c").mkdir()
    (target / "c" / "x.o").write_bytes(b"obj")
    (target / "empty_cache_dir" / "build").mkdir(parents=True)
    with atomic_output(target) as tmp:   # only build caches: no --force needed
        assert snapshot(tmp) == {"build/libtvsim_x-0123.so": b"\x7fELF", "c/x.o": b"obj"}
        (tmp / "c" / "x.c").write_text("int x;")
    assert snapshot(target) == {"build/libtvsim_x-0123.so": b"\x7fELF", "c/x.o": b"obj",
                                "c/x.c": b"int x;"}
    # the copy is independent of the previous tree (no shared inodes)
    assert (target / "c" / "x.o").stat().st_nlink == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    with atomic_output(empty) as tmp:
        (tmp / "f").write_text("1")
    assert snapshot(empty) == {"f": b"1"}


def test_copy_existing_updates_in_place(tmp_path):
    target = tmp_path / "generated"
    previous(target)
    with atomic_output(target, copy_existing=True) as tmp:
        (tmp / "a.txt").write_text("new a")
    assert snapshot(target) == {"a.txt": b"new a", "sub/b.txt": b"old b"}


def test_stale_temporary_trees_of_killed_runs_are_cleaned(tmp_path):
    target = tmp_path / "out"
    before = previous(target)
    new, old, lock = temp_paths(target)
    new.mkdir()
    (new / "junk").write_text("from a killed run")
    with atomic_output(target, force=True) as tmp:
        assert not (tmp / "junk").exists()
        (tmp / "f").write_text("1")
    assert leftovers(target) == []
    # killed between the two renames of the fallback: only the old tree exists
    shutil.rmtree(target)
    old.mkdir()
    for rel, data in before.items():
        (old / rel).parent.mkdir(parents=True, exist_ok=True)
        (old / rel).write_bytes(data)
    with pytest.raises(OutputExists):
        with atomic_output(target):
            pass
    assert snapshot(target) == before and leftovers(target) == []


def test_rename_fallback_without_exchange(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    target = tmp_path / "out"
    previous(target)
    with atomic_output(target, force=True) as tmp:
        (tmp / "f").write_text("1")
    assert snapshot(target) == {"f": b"1"} and leftovers(target) == []


def test_concurrent_writer_is_refused(tmp_path):
    target = tmp_path / "out"
    with atomic_output(target) as tmp:
        (tmp / "f").write_text("1")
        with pytest.raises(OutputError, match="another tvswarm run is writing this directory"):
            with atomic_output(target, force=True):
                pass
        assert temp_paths(target)[2].exists()       # the first run's lock is still there
    assert snapshot(target) == {"f": b"1"} and leftovers(target) == []


def test_refuses_directories_holding_the_cwd_or_a_repository(tmp_path, monkeypatch):
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    with pytest.raises(OutputError, match="holds a .git repository"):
        with atomic_output(repo, force=True):
            pass
    work = tmp_path / "work"
    (work / "inner").mkdir(parents=True)
    monkeypatch.chdir(work / "inner")
    for t in (work, work / "inner"):
        with pytest.raises(OutputError, match="contains the current directory"):
            with atomic_output(t, force=True):
                pass
    assert (repo / ".git").is_dir() and (work / "inner").is_dir()


def test_target_that_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match="is not a directory"):
        with atomic_output(f, force=True):
            pass
    assert f.read_text() == "x"


# ---------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------


def test_codegen_refuses_non_empty_without_force(tmp_path, capsys):
    out = tmp_path / "gen"
    before = previous(out)
    assert main(["codegen", str(SINGLE), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"tvswarm: error: -o: {out}: exists and is not empty; pass --force to "
                   f"replace its contents\n")
    assert snapshot(out) == before
    assert main(["codegen", str(SINGLE), "-o", str(out), "--force"]) == 0
    printed = capsys.readouterr().out.split()
    assert sorted(printed) == sorted(str(out / n) for n in ("paper_single.h", "paper_single.c",
                                                            "Makefile"))
    assert set(snapshot(out)) == {"paper_single.h", "paper_single.c", "Makefile"}
    assert leftovers(out) == []
    # the same again: the output is not empty any more, so --force is needed again
    assert main(["codegen", str(SINGLE), "-o", str(out)]) == 2


def test_codegen_force_keeps_the_users_main_c(tmp_path, capsys):
    """`tvswarm codegen -o DIR --force` once deleted a user's own main.c from DIR; now it
    exits 2 naming the file, and main.c and the previous output are untouched."""
    out = tmp_path / "gen"
    assert main(["codegen", str(SINGLE), "-o", str(out)]) == 0
    (out / "main.c").write_text('#include "paper_single.h"\nint main(void) { return 0; }\n')
    before = snapshot(out)
    capsys.readouterr()
    assert main(["codegen", str(SINGLE), "-o", str(out), "--force"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tvswarm: error: -o: {out}: --force replaces only files tvswarm wrote")
    assert "main.c" in err and err.count("\n") == 1
    assert snapshot(out) == before and leftovers(out) == []


def test_simulate_and_paper_refuse_non_empty_without_force(tmp_path, capsys):
    out = tmp_path / "run"
    before = previous(out)
    assert main(["simulate", str(SINGLE), "--out", str(out), "--t-end", "0.1"]) == 2
    assert "--out: " in capsys.readouterr().err
    assert main(["paper", "--out", str(out), "--quick"]) == 2
    err = capsys.readouterr().err
    assert err == (f"tvswarm: error: --out: {out}: exists and is not empty; pass --force to "
                   f"replace its contents\n")
    assert snapshot(out) == before


def _as_from_a_shell():
    """In the child before exec: SIGINT and SIGTERM at their defaults and unblocked, as a
    shell starts a command.  A test runner's worker may ignore SIGINT (seen under
    pytest-xdist in the full suite), and an ignored signal stays ignored across exec, so
    the child would never see the Ctrl-C these tests send."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def _spawn(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "verify.cli", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            preexec_fn=_as_from_a_shell)


def _wait_for(path: Path, proc, timeout=120.0):
    end = time.monotonic() + timeout
    while not path.exists():
        assert proc.poll() is None, f"finished before {path} appeared: {proc.communicate()}"
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.002)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_simulate_keeps_previous_output(tmp_path, sig):
    out = tmp_path / "run"
    before = previous(out)
    new = temp_paths(out)[0]
    proc = _spawn(["simulate", str(SINGLE), "--out", str(out), "--force", "--t-end", "2",
                   "--dt", "1e-4"], tmp_path)
    _wait_for(new / "c" / "paper_single.c", proc)     # midway: C written, compiling next
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "tvswarm: interrupted" in err
    assert snapshot(out) == before
    assert leftovers(out) == []        # temporary tree and lock removed


def test_killed_simulate_keeps_previous_output_and_next_run_cleans_up(tmp_path):
    out = tmp_path / "run"
    before = previous(out)
    new = temp_paths(out)[0]
    proc = _spawn(["simulate", str(SINGLE), "--out", str(out), "--force", "--t-end", "0.2",
                   "--dt", "1e-3"], tmp_path)
    _wait_for(new / "c" / "paper_single.c", proc)
    proc.kill()
    proc.wait()
    assert snapshot(out) == before     # SIGKILL: nothing to clean up with, still intact
    assert new.exists()
    assert main(["simulate", str(SINGLE), "--out", str(out), "--force", "--t-end", "0.2",
                 "--dt", "1e-3"]) == 0
    files = snapshot(out)
    assert "metrics.json" in files and "a.txt" not in files
    assert any(k.startswith("build/libtvsim_paper_single-") for k in files)
    assert leftovers(out) == []
    # a second run reuses the cached build (same temporary path, same hash): no --force
    # needed for the cache, but the metrics make the directory non-empty
    so = sorted(k for k in files if k.startswith("build/"))
    assert main(["simulate", str(SINGLE), "--out", str(out), "--force", "--t-end", "0.2",
                 "--dt", "1e-3"]) == 0
    assert sorted(k for k in snapshot(out) if k.startswith("build/")) == so


def _repo_copy(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "examples", root / "examples")
    shutil.copytree(ROOT / "generated", root / "generated")
    return root


def test_interrupted_regenerate_never_partly_overwrites_generated(tmp_path):
    root = _repo_copy(tmp_path)
    gen = root / "generated"
    for p in gen.rglob("*.c"):        # every backend folder is out of date
        p.write_text(p.read_text() + "/* stale */\n")
    before = snapshot(gen)
    new = temp_paths(gen)[0]
    code = ("import sys; from pathlib import Path; from codegen.regenerate import run; "
            "sys.exit(run(False, root=Path(sys.argv[1])))")
    proc = subprocess.Popen([sys.executable, "-c", code, str(root)], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            preexec_fn=_as_from_a_shell)
    _wait_for(new, proc)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert snapshot(gen) == before and leftovers(gen) == []
    # run to the end: every folder is rewritten at once, build products survive
    (gen / "paper_single" / "sympy" / "paper_single.o").write_bytes(b"obj")
    proc = subprocess.run([sys.executable, "-c", code, str(root)], cwd=tmp_path,
                          capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr
    after = snapshot(gen)
    committed = snapshot(ROOT / "generated")
    from conftest import golden_casadi_mismatch, in_ci
    # the CasADi backend's golden C holds for the locked CasADi only (conftest)
    same = golden_casadi_mismatch(ROOT / "generated") is None or in_ci()
    golden = (lambda k: not k.endswith(".o") and (same or not k.split("/")[1].startswith("casadi")))
    assert {k: v for k, v in after.items() if golden(k)} == {k: v for k, v in committed.items()
                                                             if golden(k)}
    assert after["paper_single/sympy/paper_single.o"] == b"obj"
    assert leftovers(gen) == []


def test_regenerate_failing_midway_changes_nothing(tmp_path, monkeypatch):
    import codegen.regenerate as regen
    root = _repo_copy(tmp_path)
    gen = root / "generated"
    for p in gen.rglob("*.h"):
        p.write_text(p.read_text() + "/* stale */\n")
    before = snapshot(gen)
    real, calls = regen.render, []

    def render(der, backend, *rest):
        calls.append(backend)
        if len(calls) == 3:
            raise RuntimeError("disk full")
        return real(der, backend, *rest)

    monkeypatch.setattr(regen, "render", render)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RuntimeError, match="disk full"):
        regen.run(False, root=root, out=open(os.devnull, "w"))
    assert len(calls) == 3               # two targets were already rewritten in the copy
    assert snapshot(gen) == before and leftovers(gen) == []
