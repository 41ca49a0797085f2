"""One compiled controller, callable from Python (in the spirit of CasADi's ``external``).

    from codegen.compiled import CompiledController
    ctrl = CompiledController(derivation, "casadi")     # or "sympy"
    ctrl.phi(1, 0.5, [0.1, 0.2], [0.0, 0.0])            # NAME_phi through ctypes
    f32 = CompiledController(derivation, "sympy", scalar="float")   # single precision

The C of ``derivation`` is generated (:func:`codegen.emit.generate`) and compiled once
into a shared library with :data:`codegen.toolchain.STRICT_CFLAGS` and
:func:`codegen.toolchain.compiler`.  Builds are content addressed: the key is a SHA-256
of the generated sources, the backend, the compiler command and the flags.  A key
already loaded in this process returns the loaded library; one on disk (``build_dir``)
is loaded without compiling.  Generated files and libraries are written under a
temporary name and moved into place with ``os.replace``, so concurrent builders
(processes, threads) never see half-written files.

The methods (``grad``, ``hessian``, ``phi``, ``S``, ``potential``, ``potential_grad``,
``control``) and their validation are those of :class:`symbolic.numeric.ControllerTerms`
(the same calls as :class:`symbolic.numeric.NumericTerms`); each calls ``NAME_<method>``
of the generated header.  :meth:`CompiledController.from_library` binds the same API in
a library that already contains the controller (e.g. the simulation harness, which
links sim.c with the generated C).

``scalar="float"`` binds a single-precision controller (``--scalar float``): the same
generated C compiled with ``-DNAME_FLOAT`` (:mod:`codegen.c.real`) and
:data:`codegen.toolchain.FLOAT_CFLAGS` (the strict flags plus
``-Wdouble-promotion -Wfloat-conversion``), its arguments are passed as ``c_float``
scalars and float32 arrays (the inputs rounded to the nearest float; ``NAME_params``
has float fields), and every result comes back as float64 arrays holding the float
values exactly.
"""

from __future__ import annotations

import ctypes as C
import hashlib
import os
import re
import shlex
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from codegen import CodegenError
from codegen.c.real import float_define
from codegen.emit import generate
from codegen.toolchain import FLOAT_CFLAGS, STRICT_CFLAGS, compiler
from symbolic.derive import Derivation
from symbolic.numeric import ControllerTerms
from symbolic.spec import Problem

_I, _PI = C.c_int, C.POINTER(C.c_int)
#: the ctypes scalar and NumPy dtype of each ``--scalar`` type
CTYPES: dict[str, tuple[type, type]] = {"double": (C.c_double, np.float64),
                                        "float": (C.c_float, np.float32)}


_STRUCTS: dict[tuple[str, bool], tuple[type, type]] = {}


def arg_structs(scalar: str = "double", estimator: bool = False) -> tuple[type, type]:
    """ctypes Structures mirroring ``NAME_agent`` and ``NAME_neighbours``
    (codegen/c/layer.py ``struct_decls``: the same fields for every controller, plus
    ``est`` for an estimator law) in the C type ``scalar``; one pair per scalar type and
    kind, so every binding shares the argtypes."""
    key = (scalar, estimator)
    if key not in _STRUCTS:
        _D = CTYPES[scalar][0]
        _PD = C.POINTER(_D)
        agent = type(f"agent_{scalar}", (C.Structure,),
                     {"_fields_": [("i", _I), ("t", _D), ("x", _PD), ("v", _PD)]})
        fields = [("n", _I), ("ids", _PI), ("rel_x", _PD), ("rel_v", _PD), ("initial", _PI)]
        nbrs = type(f"neighbours_{scalar}{'_est' if estimator else ''}", (C.Structure,),
                    {"_fields_": fields + ([("est", _PD)] if estimator else [])})
        _STRUCTS[key] = (agent, nbrs)
    return _STRUCTS[key]


def signatures(scalar: str = "double", estimator: bool = False) -> tuple[dict, dict]:
    """ctypes signatures (argtypes, restype) of the C API, NAME_ prefix left out, in
    the C type ``scalar``: (the kernels and control layer, the law functions of a
    non-default law (symbolic.law; codegen/c/law.py), with NAME_estimate for an
    estimator law).  The control functions take ``NAME_agent *`` and
    ``NAME_neighbours *`` (:func:`arg_structs`)."""
    _D = CTYPES[scalar][0]
    _PD = C.POINTER(_D)
    _PA, _PN = (C.POINTER(t) for t in arg_structs(scalar, estimator))
    api = {
        "grad": ([_I, _D, _PD, _PD], None),
        "hessian": ([_I, _D, _PD, _PD], None),
        "phi": ([_I, _D, _PD, _PD, _PD], None),
        "S": ([_I, _D, _PD, _PD, _PD], None),
        "potential": ([_PD, _I], _D),
        "potential_grad": ([_PD, _I, _PD], None),
        "control": ([_PA, _PN, _PD], None),
        "control_gains": ([_PA, _PN, _D, _D, _PD], None),
    }
    law = {
        "state_init": ([_I, _PD, _PD], None),
        "control_law": ([_PA, _PD, _PN, _D, _D, _PD, _PD], None),
    }
    if estimator:
        law["estimate"] = ([_PA, _PD, _PD], None)
    return api, law


#: the double signatures (:func:`signatures`)
SIGNATURES, LAW_SIGNATURES = signatures("double")
#: outputs are pre-filled with this value, so an element the C does not write shows
OUTPUT_FILL = 12345.0


def params_struct(problem: Problem, scalar: str = "double") -> type:
    """A ctypes Structure mirroring ``NAME_params`` of the run-time C
    (:func:`codegen.c.params.param_rows`, the same fields in the same order), in the
    C type ``scalar``."""
    from codegen.c.params import param_rows
    N = problem.N
    _D = CTYPES[scalar][0]
    fields = []
    for decl, field, _, _ in param_rows(problem):
        if "[" not in decl:
            fields.append((field, _D))
        elif field == "d":
            fields.append((field, _D * (N * N)))
        else:
            fields.append((field, _D * N))
    return type(f"{problem.name}_params", (C.Structure,), {"_fields_": fields})


def _fill_params(struct, problem: Problem, values: dict) -> None:
    """Set ``values`` (field -> number, or a sequence for array fields) on ``struct``,
    validating names, lengths and finiteness (ValueError naming the field)."""
    names = [f for f, _ in struct._fields_]
    for key, val in values.items():
        if key not in names:
            raise ValueError(f"{key}: not a field of {problem.name}_params (fields: "
                             f"{', '.join(names)})")
        cur = getattr(struct, key)
        if isinstance(cur, float):
            if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
                raise ValueError(f"{key}: expected a number, got {val!r}")
            setattr(struct, key, float(val))
            continue
        arr = np.asarray(val, dtype=float).reshape(-1)
        if arr.shape[0] != len(cur):
            raise ValueError(f"{key}: expected {len(cur)} values, got {arr.shape[0]}")
        for k, x in enumerate(arr):
            cur[k] = float(x)

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_LOCK = threading.RLock()
_LOADED: dict[str, C.CDLL] = {}


class CompileError(CodegenError):
    """The compiler failed (or is missing); ``command`` and ``stderr`` say why."""

    def __init__(self, message: str, command: Sequence[str] = (), stderr: str = ""):
        super().__init__(message)
        self.command = list(command)
        self.stderr = stderr


@dataclass(frozen=True)
class GeneratedSources:
    """The generated C of one controller in a content-addressed folder."""

    folder: Path      # holds NAME.h, NAME.c (and the backend's other files)
    name: str
    backend: str
    digest: str       # SHA-256 of the backend and of every file's name and bytes
    scalar: str = "double"


def default_build_dir() -> Path:
    """``$TVSWARM_BUILD_CACHE/compiled`` if set, else a per-user folder in the temp dir."""
    env = os.environ.get("TVSWARM_BUILD_CACHE")
    if env:
        return Path(env) / "compiled"
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"tvswarm-{uid}" / "compiled"


def generated_sources(derivation: Derivation, backend: str = "sympy",
                      root: str | Path | None = None,
                      constants: str = "runtime", scalar: str = "double") -> GeneratedSources:
    """Generate the C of ``derivation`` (its Makefile building the type ``scalar``; the
    .h and .c serve both) and move it to ``root/src/NAME-BACKEND-DIGEST`` (kept if that
    folder already exists: same digest, same bytes)."""
    if scalar not in CTYPES:
        raise ValueError(f"scalar: must be one of {', '.join(CTYPES)}, got {scalar!r}")
    if not isinstance(derivation, Derivation):
        raise TypeError(f"derivation: expected a symbolic.derive.Derivation, got "
                        f"{type(derivation).__name__}")
    name = derivation.problem.name
    if not _IDENT.match(name):
        raise ValueError(f"name must be a C identifier (the generated prefix), got {name!r}")
    root = Path(root) if root is not None else default_build_dir()
    src_root = root / "src"
    src_root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=src_root))
    try:
        generate(derivation, tmp, backend=backend, constants=constants, scalar=scalar)
        digest = hashlib.sha256(f"{backend}\0{constants}".encode())
        for f in sorted(p for p in tmp.iterdir() if p.is_file()):
            digest.update(b"\0" + f.name.encode() + b"\0" + f.read_bytes())
        hexd = digest.hexdigest()
        folder = src_root / f"{name}-{backend}-{hexd[:20]}"
        if not folder.is_dir():
            try:
                os.replace(tmp, folder)
            except OSError:          # another builder moved the same sources first
                pass
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return GeneratedSources(folder, name, backend, hexd, scalar)


def compile_command(sources: GeneratedSources, out: Path,
                    cflags: Sequence[str] = STRICT_CFLAGS) -> list[str]:
    """The compile of ``sources`` into the shared library ``out`` (``-DNAME_FLOAT`` for
    a float controller, whatever ``cflags``)."""
    real = [f"-D{float_define(sources.name)}"] if sources.scalar == "float" else []
    return [*compiler(), *cflags, *real, "-fPIC", "-shared", f"-I{sources.folder}",
            str(sources.folder / f"{sources.name}.c"), "-o", str(out), "-lm"]


def build_library(sources: GeneratedSources, build_dir: str | Path | None = None,
                  cflags: Sequence[str] = STRICT_CFLAGS) -> Path:
    """Compile (or reuse) ``build_dir/libNAME-KEY.so``; KEY hashes the sources' digest,
    the compiler command and the flags."""
    build_dir = Path(build_dir) if build_dir is not None else default_build_dir()
    key = _library_key(sources, cflags)
    out = build_dir / f"lib{sources.name}-{key[:20]}.so"
    if out.is_file():
        return out
    build_dir.mkdir(parents=True, exist_ok=True)
    tmp = build_dir / f".{out.name}.{os.getpid()}.{threading.get_ident()}.tmp"
    cmd = compile_command(sources, tmp, cflags)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise CompileError(f"C compiler {cmd[0]!r} not found (set $CC)", cmd) from exc
    if proc.returncode != 0 or proc.stderr.strip():
        tmp.unlink(missing_ok=True)
        raise CompileError(f"compiling the generated controller {sources.name!r} "
                           f"({sources.backend}) failed (exit {proc.returncode}):\n"
                           f"$ {shlex.join(cmd)}\n{proc.stderr.strip()}", cmd, proc.stderr)
    os.replace(tmp, out)
    return out


def _library_key(sources: GeneratedSources, cflags: Sequence[str]) -> str:
    cmd = compile_command(sources, Path("OUT"), cflags)
    cmd = [c for c in cmd if not c.startswith("-I") and c != str(sources.folder /
                                                                   f"{sources.name}.c")]
    return hashlib.sha256("\0".join([sources.digest, *cmd]).encode()).hexdigest()


def _load(path: Path) -> C.CDLL:
    key = str(Path(path).resolve())
    with _LOCK:
        lib = _LOADED.get(key)
        if lib is None:
            lib = _LOADED[key] = C.CDLL(key)
        return lib


class CompiledController(ControllerTerms):
    """The generated C API of one controller, bound with ctypes (module docstring)."""

    def __init__(self, derivation: Derivation, backend: str = "sympy", *,
                 build_dir: str | Path | None = None,
                 cflags: Sequence[str] | None = None, constants: str = "runtime",
                 params: dict | None = None, scalar: str = "double"):
        root = Path(build_dir) if build_dir is not None else default_build_dir()
        if cflags is None:
            cflags = FLOAT_CFLAGS if scalar == "float" else STRICT_CFLAGS
        with _LOCK:
            sources = generated_sources(derivation, backend, root, constants, scalar)
            path = build_library(sources, root, cflags)
        self._bind(_load(path), derivation.problem, backend, scalar)
        self.sources = sources
        self.library_path = path
        if params:
            self._set_params(params)

    # -- run-time parameters -------------------------------------------------------------
    @property
    def runtime(self) -> bool:
        """The C takes ``NAME_params`` (``--constants runtime``)."""
        return self._params is not None

    @property
    def params(self):
        """This object's ``NAME_params`` (a ctypes Structure; None for a compiled-in
        controller).  Change it with :meth:`with_params`."""
        return self._params

    def params_default(self):
        """``NAME_params_default()`` of the C (the spec's values)."""
        if not self.runtime:
            raise ValueError("params_default: this controller has its constants compiled in")
        return self._c["params_default"]()

    def with_params(self, **values) -> "CompiledController":
        """The same controller with other run-time parameters, e.g.
        ``ctl.with_params(beta=3.0, w=[1, 2, 3, 4])`` (fields of ``NAME_params``; array
        fields as sequences); the library is shared, nothing is recompiled."""
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other._set_params(values)
        return other

    def _set_params(self, values: dict) -> None:
        if not self.runtime:
            raise ValueError("params: this controller has its constants compiled in "
                             "(constants='compiled')")
        new = self._ptype()
        C.pointer(new)[0] = self._params
        _fill_params(new, self.problem, values)
        self._params = new

    def _p(self):
        return (C.byref(self._params),) if self.runtime else ()

    def _nbr(self, i: int, n: int):
        """Neighbour ids for a uniform spacing (any other agent: d_ij = d)."""
        if not self.runtime:
            return ()
        if not n:
            return (None,)
        if not self.problem.swarm.uniform:
            raise ValueError("nb: a per-pair spacing table needs the neighbours' agent "
                             "indices: control(..., nb=[j, ...]) (or control_gains / "
                             "control_law with nb=)")
        j = 2 if i == 1 else 1
        return ((C.c_int * n)(*([j] * n)),)

    # -- batched form over agents ----------------------------------------------------------
    def phi_batch(self, t, X, V=None) -> np.ndarray:
        """phi_i(t, X[i-1], V[i-1]) for every agent i = 1..N: X, V of shape (N, m) ->
        (N, m) (one tight loop over the agents in C calls; V unused for the single
        integrator)."""
        X = self._in(X)
        if X.shape != (self.N, self.m):
            raise ValueError(f"X: expected shape ({self.N}, {self.m}), got {X.shape}")
        Vc = self._in(V)
        if Vc is not None and Vc.shape != X.shape:
            raise ValueError(f"V: expected shape {X.shape}, got {Vc.shape}")
        if Vc is None and self.dynamics == "double":
            raise ValueError("V: required for the double integrator")
        out = self._out(X.shape)
        fn, p, t = self._c["phi"], self._p(), float(t)
        for k in range(self.N):
            fn(*p, k + 1, t, self._ptr(X[k]), None if Vc is None else self._ptr(Vc[k]),
               self._ptr(out[k]))
        return out.astype(float)

    def control_batch(self, t, X, V=None, initial=None) -> np.ndarray:
        """u_i of every agent (NAME_control) with the neighbours N_i = {j : |x_i - x_j| <
        R} taken from X (N, m) (and V): shape (N, m).  ``initial`` (N, N) booleans:
        initial[i-1][j-1] when (i, j) were neighbours at t = 0 (barrier potential);
        None: every current neighbour is taken as an initial pair (right at t = 0).
        Each pair's d_ij is read with the neighbour's index."""
        X = np.asarray(X, dtype=float)
        if X.shape != (self.N, self.m):
            raise ValueError(f"X: expected shape ({self.N}, {self.m}), got {X.shape}")
        V = np.zeros_like(X) if V is None else np.asarray(V, dtype=float)
        if V.shape != X.shape:
            raise ValueError(f"V: expected shape {X.shape}, got {V.shape}")
        if initial is None:
            ini_m = np.ones((self.N, self.N), dtype=bool)
        else:
            ini_m = np.asarray(initial)
            if ini_m.shape != (self.N, self.N) or ini_m.dtype != bool:
                raise ValueError(f"initial: expected ({self.N}, {self.N}) booleans (pairs "
                                 f"that were neighbours at t = 0), got shape "
                                 f"{ini_m.shape} of {ini_m.dtype}")
            if not np.array_equal(ini_m, ini_m.T):
                raise ValueError("initial: must be symmetric (a pair is initial for both "
                                 "agents)")
        R = self._params.R if self.runtime else self.problem.swarm.R
        out = np.empty_like(X)
        for k in range(self.N):
            rel = X[k] - X
            r = np.sqrt(np.sum(rel * rel, axis=1))
            nb = [j for j in range(self.N) if j != k and r[j] < R]
            rx = self._in(rel[nb]) if nb else None
            rv = self._in((V[k] - V)[nb]) if nb else None
            ini = (C.c_int * len(nb))(*[int(ini_m[k, j]) for j in nb]) if nb else None
            ids = (C.c_int * len(nb))(*[j + 1 for j in nb]) if nb else None
            o = self._out(self.m)
            xk, vk = self._in(X[k]), self._in(V[k])
            ag, nbs = self._structs(k + 1, float(t), xk, vk, len(nb), ids, rx, rv, ini)
            self._c["control"](*self._p(), C.byref(ag), C.byref(nbs), self._ptr(o))
            out[k] = o
        return out

    @classmethod
    def from_library(cls, library: C.CDLL | str | Path, problem: Problem | Derivation,
                     backend: str = "sympy", scalar: str = "double") -> "CompiledController":
        """Bind the API in a library that already holds the controller of ``problem``
        (e.g. a loaded simulation harness, ``Harness.lib``) in the C type ``scalar``."""
        if isinstance(problem, Derivation):
            problem = problem.problem
        if not isinstance(problem, Problem):
            raise TypeError(f"problem: expected a Problem or Derivation, got "
                            f"{type(problem).__name__}")
        self = cls.__new__(cls)
        lib = library if isinstance(library, C.CDLL) else _load(Path(library))
        self._bind(lib, problem, backend, scalar)
        self.sources = None
        self.library_path = Path(lib._name) if getattr(lib, "_name", None) else None
        return self

    def _bind(self, lib: C.CDLL, problem: Problem, backend: str, scalar: str = "double") -> None:
        if scalar not in CTYPES:
            raise ValueError(f"scalar: must be one of {', '.join(CTYPES)}, got {scalar!r}")
        self.problem = problem
        self.backend = backend
        self.scalar = scalar
        self._real, self._dtype = CTYPES[scalar]
        self._pr = _PD = C.POINTER(self._real)
        _D = self._real
        self.name = problem.name
        self.lib = lib
        self._c = {}
        self._params = self._ptype = None
        self._est = problem.law.program(problem.dynamics).estimator
        api, law = signatures(scalar, self._est is not None)
        sigs = dict(api)
        if not problem.law.is_default:
            sigs.update(law)
        if hasattr(lib, f"{self.name}_params_default"):      # --constants runtime
            # one Structure type per loaded library: every binding of it shares the
            # argtypes of its functions (ctypes checks the pointer's type)
            self._ptype = getattr(lib, "_tvswarm_params_type", None)
            if self._ptype is None:
                self._ptype = params_struct(problem, scalar)
                lib._tvswarm_params_type = self._ptype
            pp = C.POINTER(self._ptype)
            sigs = {k: (([pp] if k not in ("potential", "potential_grad") else [])
                        + list(a), r) for k, (a, r) in sigs.items()}
            sigs["potential"] = ([_PD, _I, _D, _D], _D)
            sigs["potential_grad"] = ([_PD, _I, _D, _D, _PD], None)
            sigs["params_default"] = ([], self._ptype)
        for k, (args, res) in sigs.items():
            try:
                fn = getattr(lib, f"{self.name}_{k}")
            except AttributeError:
                raise CodegenError(f"library {getattr(lib, '_name', lib)} has no "
                                   f"{self.name}_{k} (not a controller of "
                                   f"{self.name!r}?)") from None
            fn.argtypes, fn.restype = args, res
            self._c[k] = fn
        if self._ptype is not None:
            self._params = self._c["params_default"]()

    def __repr__(self) -> str:
        return (f"CompiledController({self.name!r}, backend={self.backend!r}, "
                f"scalar={self.scalar!r}, library={str(self.library_path)!r})")

    # -- evaluation (points validated by ControllerTerms) ------------------------------
    def _ptr(self, a: np.ndarray | None):
        return None if a is None else a.ctypes.data_as(self._pr)

    def _in(self, a) -> np.ndarray | None:
        """An input array in the C type (float: rounded to the nearest float)."""
        return None if a is None else np.ascontiguousarray(a, dtype=self._dtype)

    def _out(self, shape) -> np.ndarray:
        return np.full(shape, OUTPUT_FILL, dtype=self._dtype)

    def _agent(self, kind, i, t, x, v):
        m = self.m
        size = m * m if kind == "hessian" else m
        batch = t.shape
        out = self._out((*batch, size))
        fn = self._c[kind]
        for idx in np.ndindex(*batch):
            xi = self._in(x[idx])
            o = out[idx]
            if kind in ("grad", "hessian"):
                fn(*self._p(), i, float(t[idx]), self._ptr(xi), self._ptr(o))
            else:
                vi = self._in(None if v is None else v[idx])
                fn(*self._p(), i, float(t[idx]), self._ptr(xi), self._ptr(vi), self._ptr(o))
        out = out.astype(float)
        return out.reshape(*batch, m, m) if kind == "hessian" else out

    def _potential(self, rel, initial):
        batch = rel.shape[:-1]
        out = np.empty(batch)
        for idx in np.ndindex(*batch):
            out[idx] = self._c["potential"](self._ptr(self._in(rel[idx])), int(initial),
                                            *self._rd())
        return out

    def _potential_grad(self, rel, initial):
        batch = rel.shape[:-1]
        out = self._out((*batch, self.m))
        for idx in np.ndindex(*batch):
            self._c["potential_grad"](self._ptr(self._in(rel[idx])), int(initial),
                                      *self._rd(), self._ptr(out[idx]))
        return out.astype(float)

    def _rd(self):
        """(R, d) of the run-time potential kernels (the spec's smallest d_ij for a
        per-pair table); () for a compiled-in controller."""
        if not self.runtime:
            return ()
        d = self._params.d
        return (self._params.R, d if isinstance(d, float) else self.problem.swarm.d)

    @property
    def _per_pair_spacing(self) -> bool:
        """The run-time C reads d_ij = NAME_pair_spacing(p, i, nbr[k]) per neighbour."""
        return self.runtime

    def _control(self, i, t, x, v, n, rx, rv, flags, gains=None, nb=None):
        """NAME_control (compiled-in gains) or, with ``gains``, NAME_control_gains;
        ``nb`` the neighbours' agent indices (validated by ControllerTerms), else
        :meth:`_nbr`'s stand-ins for a uniform spacing."""
        out = self._out(self.m)
        ini = (C.c_int * n)(*[int(b) for b in flags]) if n else None
        keep = [self._in(a) for a in (x, v, rx, rv)]     # alive during the call
        if nb is not None and n:
            ids = (C.c_int * n)(*nb)
        else:
            ids = (self._nbr(i, n) or (None,))[0]
        ag, nbs = self._structs(i, t, keep[0], keep[1], n, ids, keep[2], keep[3], ini)
        if gains is None:
            self._c["control"](*self._p(), C.byref(ag), C.byref(nbs), self._ptr(out))
        else:
            self._c["control_gains"](*self._p(), C.byref(ag), C.byref(nbs), gains[0], gains[1],
                                     self._ptr(out))
        return out.astype(float)

    def _structs(self, i, t, x, v, n, ids, rx, rv, ini, est=None):
        """The ``NAME_agent`` and ``NAME_neighbours`` of one call (the arrays must stay
        alive until the call returns); ``est`` the neighbours' estimates (estimator law)."""
        agent, nbrs = arg_structs(self.scalar, self._est is not None)
        ag = agent(i, t, self._ptr(x), self._ptr(v))
        cast = (lambda a: None if a is None else C.cast(a, _PI))
        extra = (self._ptr(est),) if self._est is not None else ()
        return ag, nbrs(n, cast(ids), self._ptr(rx), self._ptr(rv), cast(ini), *extra)

    def estimate(self, i, t, x, z, v=None):
        """NAME_estimate: the agent's estimate ŷ_i (law estimator; ``v`` the velocity of a
        double integrator)."""
        if self._est is None:
            raise ValueError(f"estimate: law {self.problem.law.label!r} has no estimator")
        i = self._index(i)
        x = self._in(self._vector("x", x))
        vv = self._in(self._vector("v", v)) if self._est.velocity else None
        zz = self._in(self._law_state(z))
        out = self._out(self._est.dim(self.m))
        ag, _ = self._structs(i, float(t), x, vv, 0, None, None, None, None)
        self._c["estimate"](*self._p(), C.byref(ag), self._ptr(zz), self._ptr(out))
        return out.astype(float)

    def state_init(self, i, x):
        """NAME_state_init (the default law: no state)."""
        i = self._index(i)
        zdim = self.problem.law.state_dim(self.m, self.problem.N)
        if self.problem.law.is_default:
            return np.zeros(0)
        x = self._in(self._vector("x", x))
        out = self._out(max(zdim, 1))
        self._c["state_init"](*self._p(), i, self._ptr(x), self._ptr(out))
        return out[:zdim].astype(float)

    def control_law(self, i, t, x, v, z, rel_x, rel_v, initial, alpha, beta, nb=None,
                    est=None):
        """NAME_control_law: (u_i, dz_i/dt); the default law: (control_gains, empty);
        ``est`` (n, q): the neighbours' estimates (estimator law)."""
        if self.problem.law.is_default:
            return super().control_law(i, t, x, v, z, rel_x, rel_v, initial, alpha, beta, nb)
        i = self._index(i)
        zdim = self.problem.law.state_dim(self.m, self.problem.N)
        zz = self._in(np.zeros(max(zdim, 1)) if z is None else z)
        if zz.reshape(-1).shape[0] < zdim:
            raise ValueError(f"z: expected shape ({zdim},) (the law state), got {zz.shape}")
        x = self._in(self._vector("x", x))
        vv = self._in(None if v is None else self._vector("v", v))
        n, rx, rv, flags = self._neighbours(rel_x, rel_v, initial)
        ini = (C.c_int * n)(*[int(b) for b in flags]) if n else None
        nbs = self._neighbour_ids(nb, n)
        nba = (C.c_int * n)(*nbs) if n and nbs is not None else None
        if nba is None and self.runtime:     # d_ij needs the neighbours' ids
            nba = self._nbr(i, n)[0]
        u = self._out(self.m)
        dz = self._out(max(zdim, 1))
        rx, rv = self._in(rx), self._in(rv)
        er = None
        if self._est is not None:
            q = self._est.dim(self.m)
            er = np.zeros((0, q)) if est is None and n == 0 else np.asarray(est, dtype=float)
            if er.reshape(-1, q).shape != (n, q) or er.size != n * q:
                raise ValueError(f"est: expected shape ({n}, {q}) (one estimate per "
                                 f"neighbour row), got {np.shape(est)}")
            er = self._in(er.reshape(n, q)) if n else None
        ag, nbs = self._structs(i, float(t), x, vv, n, nba, rx, rv, ini, er)
        self._c["control_law"](*self._p(), C.byref(ag), self._ptr(zz), C.byref(nbs),
                               float(alpha), float(beta), self._ptr(u), self._ptr(dz))
        return u.astype(float), dz[:zdim].astype(float)
