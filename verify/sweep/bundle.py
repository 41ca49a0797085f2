"""The generated C of a sweep travels with its tasks: no shared file system.

The client generates the controller's C once per τ (:func:`make_bundle`) and puts the
file bytes into a :class:`CBundle`, content-addressed by a SHA-256 of every file's name
and bytes.  A worker materialises a bundle in its own cache
(:func:`cache_root`: ``$TVSWARM_SWEEP_CACHE`` or ``$TMPDIR/tvswarm-sweep-<uid>``),
``<digest>/c``, and compiles it with its own copy of the harness (sim.c) into
``<digest>/build`` (:func:`verify.sim.harness.build.build_harness`, itself cached by a
hash of the command line and the sources) -- once per digest and machine; later tasks
(and later sweeps) reuse the library.  Files and libraries are written under temporary
names and moved into place, so two worker processes sharing a temp dir never see a
half-written file.

The bundle also carries the SHA-256 of the client's harness sources (sim.c, the parts
it includes, sim.h): a worker whose tvswarm has another harness refuses the bundle
(:class:`WorkerSetupError`) instead of linking a controller against an interface it was
not generated for.  Every failure to set a worker up (no C compiler, a compile error,
another tvswarm version) raises :class:`WorkerSetupError` naming the worker, which stops
the sweep on the client.
"""

from __future__ import annotations

import hashlib
import os
import socket
import tempfile
from dataclasses import dataclass
from pathlib import Path


class WorkerSetupError(RuntimeError):
    """A worker cannot run the sweep's tasks at all; the message names the worker."""


@dataclass(frozen=True)
class CBundle:
    """The generated C of one controller, shipped inside the tasks."""

    name: str                          # the C prefix NAME (the spec's name)
    files: tuple                       # ((file name, bytes), ...), sorted by name
    digest: str                        # SHA-256 of the names and bytes of ``files``
    sim_digest: str                    # SHA-256 of the client's harness sources

    @property
    def size(self) -> int:
        return sum(len(b) for _, b in self.files)


def _files_digest(files) -> str:
    h = hashlib.sha256()
    for fname, data in files:
        h.update(b"\0" + fname.encode() + b"\0" + data)
    return h.hexdigest()


def harness_digest() -> str:
    """SHA-256 of this installation's harness sources, sim.c, its parts and sim.h (the
    harness the C links with)."""
    from verify.sim.harness.build import SIM_C, SIM_H, SIM_PARTS
    return _files_digest([(f.name, f.read_bytes()) for f in (SIM_C, *SIM_PARTS, SIM_H)])


def make_bundle(gen_dir: Path, name: str) -> CBundle:
    """The bundle of the generated C files (``*.c``, ``*.h``) in ``gen_dir``."""
    gen_dir = Path(gen_dir)
    files = tuple((f.name, f.read_bytes()) for f in sorted(gen_dir.iterdir())
                  if f.is_file() and f.suffix in (".c", ".h"))
    if not any(fname == f"{name}.c" for fname, _ in files):
        raise FileNotFoundError(f"{gen_dir}: no generated {name}.c")
    return CBundle(name, files, _files_digest(files), harness_digest())


def cache_root() -> Path:
    """This worker's build cache: ``$TVSWARM_SWEEP_CACHE`` or a per-user folder of the
    worker's temp dir (``$TMPDIR``)."""
    env = os.environ.get("TVSWARM_SWEEP_CACHE")
    if env:
        return Path(env)
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"tvswarm-sweep-{uid}"


def worker_name() -> str:
    """The Dask worker running this code ("NAME (tcp://HOST:PORT)"), else host and pid."""
    try:
        from distributed import get_worker
        w = get_worker()
    except (ImportError, ValueError):
        return f"{socket.gethostname()} pid {os.getpid()}"
    name = str(w.name)
    return w.address if name == w.address else f"{name} ({w.address})"


def _write_if_changed(path: Path, data: bytes) -> None:
    if path.is_file() and path.read_bytes() == data:
        return
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def materialise(bundle: CBundle, root: Path | None = None) -> Path:
    """Write the bundle's files to ``root/<digest>/c`` (unless already there); return it."""
    if _files_digest(bundle.files) != bundle.digest:
        raise WorkerSetupError(f"worker {worker_name()}: the C bundle of {bundle.name!r} "
                               f"does not match its digest (corrupted in transit)")
    gen_dir = (root or cache_root()) / bundle.digest[:24] / "c"
    gen_dir.mkdir(parents=True, exist_ok=True)
    for fname, data in bundle.files:
        _write_if_changed(gen_dir / fname, data)
    return gen_dir


def worker_library(bundle: CBundle, root: Path | None = None) -> Path:
    """Build (or reuse) the harness library of ``bundle`` in this worker's cache."""
    from verify.sim.harness.build import HarnessBuildError, build_harness
    mine = harness_digest()
    if mine != bundle.sim_digest:
        raise WorkerSetupError(
            f"worker {worker_name()}: its tvswarm harness (sim.c, its parts, sim.h; sha256 {mine[:12]}) "
            f"differs from the client's ({bundle.sim_digest[:12]}); install the same "
            f"tvswarm on every machine")
    try:
        gen_dir = materialise(bundle, root)
        return build_harness(gen_dir, bundle.name, gen_dir.parent / "build")
    except HarnessBuildError as exc:
        raise WorkerSetupError(f"worker {worker_name()} cannot build the simulation "
                               f"harness: {exc}") from None
    except OSError as exc:
        raise WorkerSetupError(f"worker {worker_name()} cannot write its build cache "
                               f"{root or cache_root()}: {exc}") from None
