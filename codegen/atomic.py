"""Atomic output directories: nothing half-written, nothing clobbered by accident.

    from codegen.atomic import atomic_output
    with atomic_output("out/run", force=args.force) as tmp:
        write_everything_into(tmp)
    # out/run now holds exactly what was written into tmp

Every file goes into a temporary sibling directory ``.NAME.tvswarm-new`` (same parent,
so the same file system).  Only when the block finishes without an exception is it
swapped in, with one ``renameat2(RENAME_EXCHANGE)`` where the kernel has it (the old
and new trees trade places atomically) or two renames otherwise; then the old tree is
deleted.  So an exception, Ctrl-C (SIGINT) or SIGTERM midway leaves the previous
directory untouched and removes the temporary one; a SIGKILL or a power cut leaves the
previous directory untouched too, and the stale temporary directory is removed by the
next run on the same output.

An existing directory with anything in it other than build caches is only replaced
with ``force=True`` (the commands' ``--force``); otherwise :class:`OutputExists` names
the flag.  Even with ``force`` nothing is deleted that tvswarm did not write: every
output directory carries a manifest (``.tvswarm-manifest.json``, the files of the tree
as it was swapped in), and ``force`` replaces only the files listed there.  A directory
that holds any other file (a user's own ``main.c``, or anything in a directory without a
manifest) is refused with :class:`ForeignFiles`, which names those files.  Build caches — directories named ``build`` and compiled products (``.o``,
``.a``, ``.so`` ...) — never need ``--force`` and are copied into the new tree so that
builds stay cached.  The temporary name is fixed (not random) so that the compile
cache of ``verify.sim.harness.build``, whose key includes the source paths, keeps hitting
from run to run; a lock file ``.NAME.tvswarm-lock`` keeps two runs from writing the
same output at once.

Refused even with ``force``: a directory that contains the current working directory
or a ``.git`` folder (replacing it would delete far more than tvswarm's output).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import shutil
import signal
import threading
from pathlib import Path
from typing import Callable, Iterator

#: suffixes of compiled products treated as build caches (same list as codegen.regenerate)
BUILD_SUFFIXES: tuple[str, ...] = (".o", ".a", ".so", ".dylib", ".dll", ".obj", ".lib")
BUILD_DIRS: tuple[str, ...] = ("build",)
NEW_SUFFIX, OLD_SUFFIX, LOCK_SUFFIX = ".tvswarm-new", ".tvswarm-old", ".tvswarm-lock"
#: the list of files tvswarm wrote into an output directory (JSON), kept inside it
MANIFEST = ".tvswarm-manifest.json"


class OutputError(ValueError):
    """The output directory cannot be used (bad input: the commands exit with 2)."""


class OutputExists(OutputError):
    """The output directory is not empty and ``force`` was not given."""


class ForeignFiles(OutputError):
    """The output directory holds files tvswarm did not write; ``force`` will not delete
    them (``files``: their paths relative to the directory)."""

    def __init__(self, message: str, files: tuple[str, ...]):
        super().__init__(message)
        self.files = files


class Terminated(KeyboardInterrupt):
    """SIGTERM received while writing an atomic output (handled like Ctrl-C)."""


def is_build_cache(rel: Path) -> bool:
    """True for a path (relative to the output directory) that is a build cache."""
    return any(part in BUILD_DIRS for part in rel.parts[:-1]) or rel.name in BUILD_DIRS \
        or rel.suffix in BUILD_SUFFIXES


def temp_paths(target: Path) -> tuple[Path, Path, Path]:
    """(new, old, lock) sibling paths used for ``target``."""
    target = Path(target)
    return tuple(target.parent / f".{target.name}{s}"  # type: ignore[return-value]
                 for s in (NEW_SUFFIX, OLD_SUFFIX, LOCK_SUFFIX))


def _content(target: Path, keep: Callable[[Path], bool]) -> tuple[list[Path], list[Path]]:
    """(files that are not build caches, build-cache paths to carry over)."""
    other, caches = [], []
    for dirpath, dirnames, filenames in os.walk(target):
        base = Path(dirpath)
        for name in list(dirnames):
            rel = (base / name).relative_to(target)
            if keep(rel):
                caches.append(rel)
                dirnames.remove(name)       # carried over as a whole
        for name in filenames:          # (empty directories hold nothing to lose)
            rel = (base / name).relative_to(target)
            (caches if keep(rel) else other).append(rel)
    return other, caches


def read_manifest(target: Path) -> frozenset[str]:
    """The relative paths (POSIX) tvswarm recorded as written into ``target``; empty if
    there is no readable manifest (then nothing in ``target`` counts as tvswarm's)."""
    import json
    try:
        doc = json.loads((Path(target) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return frozenset()
    files = doc.get("files") if isinstance(doc, dict) and doc.get("generator") == "tvswarm" else None
    if not isinstance(files, list):
        return frozenset()
    return frozenset(f for f in files if isinstance(f, str))


def write_manifest(tree: Path) -> None:
    """Record every file now in ``tree`` (except the manifest) as written by tvswarm."""
    import json
    files = sorted(p.relative_to(tree).as_posix() for p in tree.rglob("*")
                   if (p.is_file() or p.is_symlink()) and p.name != MANIFEST)
    (tree / MANIFEST).write_text(json.dumps({"generator": "tvswarm", "files": files},
                                            indent=1) + "\n", encoding="utf-8")


def _foreign(target: Path, other: list[Path], flag: str) -> ForeignFiles | None:
    written = read_manifest(target)
    foreign = tuple(sorted(r.as_posix() for r in other if r.as_posix() not in written))
    if not foreign:
        return None
    shown = ", ".join(foreign[:5]) + (f" (and {len(foreign) - 5} more)" if len(foreign) > 5 else "")
    why = ("it has no tvswarm manifest" if not written else
           f"they are not in its tvswarm manifest {MANIFEST}")
    return ForeignFiles(
        f"{target}: {flag} replaces only files tvswarm wrote, and this directory also holds "
        f"{len(foreign)} other file{'s' if len(foreign) > 1 else ''} ({why}): {shown}; "
        f"move {'them' if len(foreign) > 1 else 'it'} away or choose another directory",
        foreign)


def _refuse(target: Path) -> str | None:
    cwd = Path.cwd().resolve()
    if target == cwd or target in cwd.parents:
        return f"{target}: refusing to replace a directory that contains the current directory"
    if (target / ".git").exists():
        return f"{target}: refusing to replace a directory that holds a .git repository"
    if target == Path(target.anchor) or target == Path.home().resolve():
        return f"{target}: refusing to replace {target}"
    return None


_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths with renameat2(RENAME_EXCHANGE); False if unsupported."""
    global _libc
    try:
        if _libc is None:
            _libc = ctypes.CDLL(None, use_errno=True)
        fn = _libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))


def _copy_cache(src: Path, dst: Path) -> None:
    if src.is_dir():
        shutil.copytree(src, dst, symlinks=True, dirs_exist_ok=True)
    else:
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst, follow_symlinks=False)


def _rmtree(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink(missing_ok=True)
    elif p.exists():
        shutil.rmtree(p, ignore_errors=True)


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    sigs = {signal.SIGINT, signal.SIGTERM}
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def atomic_output(target: str | Path, *, force: bool = False, flag: str = "--force",
                  copy_existing: bool = False,
                  keep: Callable[[Path], bool] = is_build_cache) -> Iterator[Path]:
    """Yield a temporary directory to write into; on success it replaces ``target``.

    ``force``: replace a non-empty ``target`` (else :class:`OutputExists` naming
    ``flag``) — only its build caches and the files its manifest lists; any other file
    raises :class:`ForeignFiles` before anything is written.  The new tree gets a
    manifest of its files.  ``copy_existing``: start from a copy of the current ``target`` (for
    updating a tree in place, e.g. ``generated/``), instead of from its build caches
    only.  ``keep(rel)`` says which existing paths are build caches."""
    target = Path(target)
    target = (target.resolve() if target.is_symlink() else target.absolute())
    target = target.parent.resolve() / target.name
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target}: exists and is not a directory")
    why = _refuse(target)
    if why:
        raise OutputError(why)
    target.parent.mkdir(parents=True, exist_ok=True)
    new, old, lock_path = temp_paths(target)

    lock = open(lock_path, "a")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise OutputError(f"{target}: another tvswarm run is writing this directory "
                          f"(lock {lock_path})") from None
    try:
        # a run killed between two renames (no RENAME_EXCHANGE) left only the old tree
        if not target.exists() and old.is_dir():
            os.rename(old, target)
        _rmtree(new)   # stale temporary trees of killed runs
        _rmtree(old)
        other, caches = _content(target, keep) if target.is_dir() else ([], [])
        other = [r for r in other if r.as_posix() != MANIFEST]
        if other and not force and not copy_existing:
            raise OutputExists(f"{target}: exists and is not empty; pass {flag} to replace "
                               f"its contents")
        if other and not copy_existing:
            foreign = _foreign(target, other, flag)
            if foreign is not None:
                raise foreign
        with _sigterm_as_interrupt():
            try:
                if copy_existing and target.is_dir():
                    shutil.copytree(target, new, symlinks=True)
                else:
                    new.mkdir()
                    for rel in caches:
                        _copy_cache(target / rel, new / rel)
                yield new
                if not copy_existing:
                    write_manifest(new)
            except BaseException:
                _rmtree(new)
                raise
            with _signals_blocked():
                if target.exists():
                    if _exchange(new, target):
                        _rmtree(new)            # new now holds the previous tree
                    else:
                        os.rename(target, old)
                        os.rename(new, target)
                        _rmtree(old)
                else:
                    os.rename(new, target)
        with contextlib.suppress(OSError):
            fd = os.open(target.parent, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
    finally:
        with contextlib.suppress(OSError):
            lock_path.unlink()
        lock.close()
