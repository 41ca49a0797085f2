"""Compile sim.c and one generated controller into a shared library.

    cc <flags> -c sim.c            -o <objects>/sim-<key>.o     } two compiler processes,
    cc <flags> -c <gen_dir>/NAME.c -o <objects>/NAME-<key>.o    } side by side
    cc <cflags> -shared sim-<key>.o NAME-<key>.o -o <build_dir>/libtvsim_NAME-<hash>.so -lm

with ``<flags>`` = ``<cflags> -fPIC -DTVS_NAME=NAME -DTVS_UNAME=<NAME upper-cased>
-DTVS_HEADER='"NAME.h"' <defines> -I<gen_dir>`` (TVS_UNAME: the prefix of the generated
macros, NAME_N ...; functions and types keep NAME as is).  The same flags for both files,
so the library is the one a single ``cc`` call over both sources builds.  The compiler is
`$CC` (may contain arguments, e.g. "ccache gcc") or `cc`.

Two caches, both keyed by SHA-256 of content, never of time stamps:

* the library, in ``build_dir``: by the keys of its two objects and the link flags.  An
  unchanged build returns the existing library without running the compiler.  The hash
  is part of the file name because a process cannot reload a changed library from the
  same path (dlopen returns the already-loaded one), so two builds with different flags
  or sources never share a path.
* the objects, in the object cache (:func:`object_dir`: ``$TVSWARM_CACHE/objects``,
  default ``~/.cache/tvswarm/objects``, next to the assumption cache of
  :mod:`symbolic.check_cache`; ``build_dir`` when ``TVSWARM_CACHE=off`` or the folder is
  not writable): by the compiler (its command, and the resolved path, size and mtime of
  its programs), the flags without the ``-I`` folder, the source and every header it can
  include (the ``*.h`` of gen_dir; for sim.c also the harness's ``*.h`` and the parts it
  includes, :data:`SIM_PARTS`); on a miss, sim.c's object is also looked up under a second key, of its preprocessed text (``cc -E -P``),
  so a header that changed only in comments (it quotes the cost) keeps it.  So editing
  a spec's cost recompiles NAME.c only (sim.c, 60 kB, is most of the compile time), and a
  second output folder of the same spec only links.
  At most :data:`MAX_OBJECTS` objects are kept (least recently used go first).

:func:`start_build` starts the compiles and returns at once (a :class:`HarnessBuild`;
``result()`` waits and links), so the caller can do other work meanwhile —
:func:`verify.sim.pipeline.run_spec` runs the assumption checks while the C compiles.
:func:`build_harness` is start + result.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

from codegen.c.params import macro_prefix
from codegen.c.real import float_define
from codegen.toolchain import DEFAULT_CFLAGS, STRICT_CFLAGS, compiler  # noqa: F401 (re-exported)

HARNESS_DIR = Path(__file__).resolve().parent
SIM_C = HARNESS_DIR / "sim.c"
SIM_H = HARNESS_DIR / "sim.h"
#: the parts sim.c #includes: one translation unit (static helpers), see sim.c's header
SIM_PARTS = tuple(HARNESS_DIR / f for f in ("sim_workspace.c", "sim_neighbours.c",
                                            "sim_integrators.c", "sim_records.c"))

#: objects kept in the shared object cache (each 20–200 kB)
MAX_OBJECTS = 256


def float_defines(name: str) -> tuple[str, ...]:
    """The ``defines`` of a harness whose controller (spec ``name``) is built in float
    (``--scalar float``): ``NAME_FLOAT`` (codegen.c.real), which the generated header
    and sim.c read."""
    return (float_define(name),)

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_TMP = itertools.count()


class HarnessBuildError(RuntimeError):
    """The compiler failed (or is missing); `stderr` and `command` say why."""

    def __init__(self, message: str, command: Sequence[str] = (), stderr: str = ""):
        super().__init__(message)
        self.command = list(command)
        self.stderr = stderr


def compile_flags(gen_dir: Path, name: str, cflags: Sequence[str] = DEFAULT_CFLAGS,
                  defines: Sequence[str] = ()) -> list[str]:
    """The flags both sources are compiled with (module docstring)."""
    return [*cflags, "-fPIC", f"-DTVS_NAME={name}", f"-DTVS_UNAME={macro_prefix(name)}",
            f'-DTVS_HEADER="{name}.h"',
            *(f"-D{d}" for d in defines), f"-I{gen_dir}"]


def compile_command(src: Path, obj: Path, flags: Sequence[str]) -> list[str]:
    return [*compiler(), *flags, "-c", str(src), "-o", str(obj)]


def link_command(objs: Sequence[Path], out: Path, cflags: Sequence[str] = DEFAULT_CFLAGS
                 ) -> list[str]:
    return [*compiler(), *cflags, "-fPIC", "-shared", *map(str, objs), "-o", str(out), "-lm"]


def object_dir(build_dir: Path) -> Path:
    """The shared object cache (module docstring), or ``build_dir`` without one."""
    from symbolic.check_cache import cache_dir
    shared = cache_dir()
    if shared is not None:
        d = shared.with_name("objects")
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            pass
    return build_dir


def _compiler_id() -> str:
    """The compiler command and, for each of its programs found on $PATH, the resolved
    path, size and mtime (an upgraded compiler does not reuse old objects)."""
    parts = [shlex.join(compiler())]
    for word in compiler():
        path = None if word.startswith("-") else shutil.which(word)
        if path:
            real = os.path.realpath(path)
            st = os.stat(real)
            parts.append(f"{real}:{st.st_size}:{st.st_mtime_ns}")
    return "\0".join(parts)


#: names of the objects :func:`start_build` writes (the stem, a 24-hex-digit key)
_OBJECT_NAME = re.compile(r"[A-Za-z0-9_]+(-pp)?-[0-9a-f]{24}\.o")


def _key(*parts: str | bytes) -> str:
    digest = hashlib.sha256()
    for p in parts:
        digest.update(b"\0" + (p.encode() if isinstance(p, str) else p))
    return digest.hexdigest()[:24]


def _files(paths) -> list[bytes]:
    return [f.name.encode() + b"\0" + f.read_bytes() for f in paths]


class HarnessBuild:
    """A build started by :func:`start_build`: its compiler processes run until
    :meth:`result` (wait, link, return the library) or :meth:`cancel` (stop them).
    Also a context manager that cancels an unfinished build on leaving."""

    def __init__(self, name: str, out: Path, sources: list[tuple[Path, Path]], flags: list[str],
                 jobs: list, link: list[str], tmp: Path, cache: Path):
        self.name, self.out, self.objects = name, out, [obj for _, obj in sources]
        self._sources, self._flags = sources, flags
        self._jobs, self._link, self._tmp, self._cache = jobs, link, tmp, cache
        self._done = out.is_file()

    def _fail(self, cmd, code, stderr, what="compiling") -> HarnessBuildError:
        return HarnessBuildError(
            f"{what} the simulation harness for {self.name!r} failed "
            f"(exit {code}):\n$ {shlex.join(cmd)}\n{stderr.strip()}", cmd, stderr)

    def result(self) -> Path:
        """Wait for the compiles, link, and return the library's path.  Raises
        :class:`HarnessBuildError` with the compiler's stderr when a step fails."""
        if self._done:
            return self.out
        error = None
        for proc, cmd, tmp, obj, alias in self._jobs:
            _, err = proc.communicate()
            if proc.returncode == 0 and error is None:
                os.replace(tmp, obj)   # atomic: concurrent builders never see half an object
                if alias is not None:
                    _share(obj, alias)
            else:
                tmp.unlink(missing_ok=True)
                error = error or self._fail(cmd, proc.returncode, err)
        self._jobs = []
        if error is not None:
            raise error
        _prune(self._cache)
        for src, obj in self._sources:       # pruned by another process meanwhile: again
            if not obj.is_file():
                self._jobs.append(_compile(src, obj, self._flags))
                return self.result()
        proc = _run(self._link)
        if proc.returncode != 0:
            self._tmp.unlink(missing_ok=True)
            raise self._fail(self._link, proc.returncode, proc.stderr, "linking")
        os.replace(self._tmp, self.out)
        self._done = True
        return self.out

    def cancel(self) -> None:
        """Stop the compiler processes this build started (nothing is cached)."""
        for proc, _, tmp, _, _ in self._jobs:
            if proc.poll() is None:
                proc.kill()
            proc.communicate()
            tmp.unlink(missing_ok=True)
        self._jobs = []

    def __enter__(self) -> "HarnessBuild":
        return self

    def __exit__(self, *exc) -> None:
        self.cancel()


def _run(cmd: list[str], popen: bool = False):
    try:
        if popen:
            return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True)
        return subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise HarnessBuildError(f"C compiler {cmd[0]!r} not found (set $CC)", cmd) from exc


def _compile(src: Path, obj: Path, flags: Sequence[str], alias: Path | None = None) -> tuple:
    """Start compiling ``src`` into a temporary file next to ``obj`` (a job of
    :class:`HarnessBuild`: the process, its command, the temporary file, ``obj`` and
    its second name ``alias`` or None)."""
    tmp = obj.with_name(f".{obj.name}.{os.getpid()}.{next(_TMP)}.tmp")
    cmd = compile_command(src, tmp, flags)
    return _run(cmd, popen=True), cmd, tmp, obj, alias


def _prune(d: Path) -> None:
    """Keep the :data:`MAX_OBJECTS` most recently used objects of ``d``.  Only files
    named as this module names its objects (``STEM-<24 hex>.o``) are candidates: an
    object file tvswarm did not write is never removed."""
    try:
        objs = sorted((f for f in d.glob("*.o") if _OBJECT_NAME.fullmatch(f.name)),
                      key=lambda f: f.stat().st_mtime_ns)
        for f in objs[:max(0, len(objs) - MAX_OBJECTS)]:
            f.unlink(missing_ok=True)
    except OSError:
        pass


def start_build(gen_dir: Path, name: str, build_dir: Path, *,
                cflags: Sequence[str] = DEFAULT_CFLAGS,
                defines: Sequence[str] = ()) -> HarnessBuild:
    """Start building libtvsim_<name>-<hash>.so in build_dir: the objects not in the
    object cache are compiled by compiler processes running side by side while this
    returns.  ``result()`` on the returned build waits, links and gives the path (the
    arguments are those of :func:`build_harness`)."""
    gen_dir = Path(gen_dir).resolve()
    build_dir = Path(build_dir).resolve()
    if not _IDENT.match(name):
        raise ValueError(f"name must be a C identifier (the generated prefix), got {name!r}")
    src = gen_dir / f"{name}.c"
    for f in (gen_dir / f"{name}.h", src):
        if not f.is_file():
            raise FileNotFoundError(f"generated controller file {f} does not exist")
    for d in defines:
        if not re.match(r"[A-Za-z_][A-Za-z0-9_]*(=[^\s]*)?\Z", d):
            raise ValueError(f"defines: {d!r} is not KEY or KEY=VALUE")

    flags = compile_flags(gen_dir, name, cflags, defines)
    common = [_compiler_id(), *flags[:-1], *_files(sorted(gen_dir.glob("*.h")))]
    harness_h = _files(sorted(HARNESS_DIR.glob("*.h")))
    keys = [_key("sim.c", *common, *harness_h, *_files(SIM_PARTS), SIM_C.read_bytes()),
            _key(f"{name}.c", *common, src.read_bytes())]
    cache = object_dir(build_dir)
    objects = [cache / f"sim-{keys[0]}.o", cache / f"{name}-{keys[1]}.o"]
    link = list(cflags)
    out = build_dir / f"libtvsim_{name}-{_key('so', *keys, *link)[:16]}.so"
    tmp = build_dir / f".{out.name}.{os.getpid()}.{next(_TMP)}.tmp"
    sources = list(zip((SIM_C, src), objects))
    if out.is_file():
        return HarnessBuild(name, out, sources, flags, [], [], tmp, cache)
    jobs = []
    build_dir.mkdir(parents=True, exist_ok=True)
    try:
        for source, obj in reversed(sources):     # the controller's compile starts first
            if obj.is_file():
                _touch(obj)                      # recently used: kept by _prune
                continue
            alias = _preprocessed_alias(source, obj, flags) if source == SIM_C else None
            if alias is not None and alias.is_file() and _share(alias, obj):
                _touch(alias)
                continue
            jobs.append(_compile(source, obj, flags, alias))
    except BaseException:
        HarnessBuild(name, out, sources, flags, jobs, [], tmp, cache).cancel()
        raise
    return HarnessBuild(name, out, sources, flags, jobs, link_command(objects, tmp, cflags),
                        tmp, cache)


def _touch(f: Path) -> None:
    try:
        os.utime(f)
    except OSError:
        pass


def _share(src: Path, dst: Path) -> bool:
    """``dst`` becomes the object ``src`` (a hard link, else a copy); False on failure."""
    tmp = dst.with_name(f".{dst.name}.{os.getpid()}.{next(_TMP)}.tmp")
    try:
        try:
            os.link(src, tmp)
        except OSError:
            shutil.copyfile(src, tmp)
        os.replace(tmp, dst)
        return True
    except OSError:
        Path(tmp).unlink(missing_ok=True)
        return False


def _preprocessed_alias(src: Path, obj: Path, flags: Sequence[str]) -> Path | None:
    """The object's second name in the cache: a key of the preprocessed source
    (``cc -E -P``: comments gone, macros expanded), the compiler and the flags.  A
    generated header that changed only in its comments (the cost is quoted there) or in
    declarations sim.c does not expand keeps sim.c's object.  None when preprocessing
    fails (the compile reports the error) or with -g (the line numbers then matter)."""
    if any(f.startswith("-g") for f in flags):
        return None
    try:
        proc = subprocess.run([*compiler(), *flags, "-E", "-P", str(src)],
                              capture_output=True)
    except OSError:
        return None
    if proc.returncode != 0:
        return None
    key = _key("preprocessed", _compiler_id(), *flags[:-1], proc.stdout)
    return obj.with_name(f"{src.stem}-pp-{key}.o")


def build_harness(gen_dir: Path, name: str, build_dir: Path, *,
                  cflags: Sequence[str] = DEFAULT_CFLAGS, defines: Sequence[str] = ()) -> Path:
    """Compile (or reuse) libtvsim_<name>-<hash>.so in build_dir and return its path.

    gen_dir must hold <name>.h and <name>.c implementing the NAME_* controller API.
    `defines` are extra -D macros ("KEY=VALUE" or "KEY"); a single-precision
    controller (``--scalar float``) needs :func:`float_defines`.  Raises HarnessBuildError with
    the compiler's stderr when compilation fails.
    """
    with start_build(gen_dir, name, build_dir, cflags=cflags, defines=defines) as build:
        return build.result()
