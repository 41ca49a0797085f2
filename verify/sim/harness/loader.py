"""Load a compiled harness (ctypes) and run the closed loop in C: `simulate`.

The whole time loop runs inside `tvs_run` (sim.c); Python only validates the
arguments, fills one `RunArgs` (sim.h's tvs_run_args), allocates the workspace
(`tvs_work_size`) and the record buffers of one `Records` (tvs_records) with NumPy, and
wraps the result in a `Trajectory`.  Integrators:

* "euler"        explicit Euler (single) / semi-implicit Euler (double, v += dt u;
                 x += dt v) with u from NAME_control, exactly as an embedded agent calls it;
* "implicit-sgn" the same scheme with the set-valued sign discretised implicitly in a
                 decoupled form: sgn(v_i - v_j) -> proj((v_i - v_j)/(2 beta dt)) per pair
                 (double), sgn(s_i) -> proj(s_i/(beta dt kappa_i)) per agent (single);
* "implicit-sgn-coupled"  double integrator: the implicit sign step solved for all
                 pairs jointly (projected Gauss-Seidel); single: same as "implicit-sgn".
See the header comment of sim.c for the derivations.
"""

from __future__ import annotations

import ctypes as C
import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.geometry import adjacency, components

from ..trajectory import (INTEGRATORS, STATUS_COLLISION, STATUS_EDGE_LOST, STATUS_NONFINITE,
                          STATUS_OK, Trajectory, coincident_error,
                          disconnected_error, failure_message)

# sim.h
_OK, _COLLISION, _EDGE_LOST, _NONFINITE = 0, 1, 2, 3
_ERR_DIMS, _ERR_DYNAMICS, _ERR_ARGS, _ERR_WORKSPACE, _ERR_CAPACITY = -1, -2, -3, -4, -5
_ERR_COINCIDENT, _ERR_DISCONNECTED, _ERR_NONFINITE_INPUT, _ERR_INTEGRATOR = -6, -7, -8, -9
_ERR_RECORDS = -10
_INFO_LEN = 7
_STATUS = {_OK: STATUS_OK, _COLLISION: STATUS_COLLISION, _EDGE_LOST: STATUS_EDGE_LOST,
           _NONFINITE: STATUS_NONFINITE}
_INTEGRATOR_ID = {"euler": 0, "implicit-sgn": 1, "implicit-sgn-coupled": 2}

_pd = C.POINTER(C.c_double)
_pi64 = C.POINTER(C.c_int64)
_i64 = C.c_int64


class RunArgs(C.Structure):
    """sim.h's ``tvs_run_args``: the inputs of one run (same fields, same order)."""

    _fields_ = [("n", C.c_int), ("m", C.c_int), ("dynamics", C.c_int), ("integrator", C.c_int),
                ("x0", _pd), ("v0", _pd), ("t_end", C.c_double), ("dt", C.c_double),
                ("record_every", _i64), ("R", C.c_double), ("collision_tol", C.c_double),
                ("edge_cap", _i64), ("work", C.c_void_p), ("work_bytes", _i64),
                ("gains", C.c_int), ("alpha", C.c_double), ("beta", C.c_double),
                ("params", C.c_void_p)]


class Records(C.Structure):
    """sim.h's ``tvs_records``: the record buffers of one run (NULL: not recorded), their
    capacity and the run's status outputs (same fields, same order)."""

    _fields_ = [("max_records", _i64), ("t", _pd), ("x", _pd), ("v", _pd), ("min_dist", _pd),
                ("edges_lost", _pi64), ("W", _pd), ("W1", _pd), ("max_phi_l1", _pd),
                ("pi_phi", _pd), ("switches", _pi64), ("edges", _pi64), ("z", _pd),
                ("records", _i64), ("steps", _i64), ("agent_a", _i64), ("agent_b", _i64),
                ("what", _i64), ("n_init", _i64), ("sweeps", _i64), ("capped", _i64),
                ("builds", _i64), ("fail_time", C.c_double), ("fail_value", C.c_double)]


#: Records buffer -> (Trajectory field, dtype)
_RECORD_FIELDS = {"t": ("t", float), "x": ("x", float), "v": ("v", float),
                  "min_dist": ("min_distance", float), "edges_lost": ("edges_lost", np.int64),
                  "W": ("W", float), "W1": ("W1", float), "max_phi_l1": ("max_phi_l1", float),
                  "pi_phi": ("pi_phi_norm", float), "switches": ("sign_switches", np.int64),
                  "edges": ("edges", np.int64)}


@dataclass(frozen=True)
class Harness:
    """A loaded libtvsim_<NAME>.so and the constants compiled into it."""

    lib: C.CDLL
    name: str
    path: Path
    N: int
    m: int
    dynamics: int        # 1 single, 2 double integrator
    alpha: float
    beta: float
    R: float
    d: float
    law_state: int = 0   # doubles of law state per agent (symbolic.law; 0: stateless)
    law: bool = False    # built with -DTVS_LAW: u from NAME_control_law


def law_defines(problem) -> tuple[str, ...]:
    """The -D macros sim.c needs for ``problem``'s law (symbolic.law): none for the
    paper's law, ``TVS_LAW`` (and ``TVS_LAW_EXT`` for extension, ``TVS_LAW_PAIRWISE``
    for pairwise: switches counted per pair) otherwise."""
    if problem.law.is_default:
        return ()
    prog = problem.law.program(problem.dynamics)
    return ("TVS_LAW",) + (("TVS_LAW_EXT",) if prog.internal_velocity else ()) + \
        (("TVS_LAW_PAIRWISE",) if prog.sign_site == "edge" and prog.edge_arg == "grad" else ()) + \
        (("TVS_LAW_EST",) if prog.estimator is not None else ())


def load_harness(so_path: Path, name: str) -> Harness:
    """Load a library built by `build_harness` and check it was built for `name`."""
    so_path = Path(so_path)
    lib = C.CDLL(str(so_path))
    lib.tvs_info.argtypes = [_pd, C.c_int]
    lib.tvs_info.restype = C.c_int
    lib.tvs_name.argtypes = []
    lib.tvs_name.restype = C.c_char_p
    if not hasattr(lib, "tvs_run"):
        raise ValueError(f"{so_path} has no tvs_run (built from an older sim.c)")
    for fn, argtypes, restype in (
            ("tvs_num_steps", [C.c_double, C.c_double], C.c_int64),
            ("tvs_work_size", [C.POINTER(RunArgs)], C.c_int64),
            ("tvs_run", [C.POINTER(RunArgs), C.POINTER(Records)], C.c_int),
            ("tvs_params_bytes", [], C.c_int64),
            ("tvs_law_state_dim", [], C.c_int),
            ("tvs_run_args_bytes", [], C.c_int64),
            ("tvs_records_bytes", [], C.c_int64)):
        getattr(lib, fn).argtypes = argtypes
        getattr(lib, fn).restype = restype
    for struct, fn in ((RunArgs, lib.tvs_run_args_bytes), (Records, lib.tvs_records_bytes)):
        if C.sizeof(struct) != fn():
            raise ValueError(f"{so_path}: {struct.__name__} is {C.sizeof(struct)} bytes, the "
                             f"library's struct {fn()} (sim.h and loader.py disagree)")
    law_state = int(lib.tvs_law_state_dim())
    has_law = hasattr(lib, f"{name}_control_law")
    if hasattr(lib, "tvs_control_loop"):      # controller-only limit (bench.harness)
        _pi = C.POINTER(C.c_int)
        lib.tvs_control_loop.argtypes = [C.c_int, C.c_int, C.c_double, C.c_double, _pd, _pd,
                                         _pi, _pi,
                                         _pd, _pd, _pi, C.c_int64, _pd]
        lib.tvs_control_loop.restype = C.c_int
    built_for = lib.tvs_name().decode()
    if built_for != name:
        raise ValueError(f"{so_path} was built for controller {built_for!r}, not {name!r}")
    info = (C.c_double * _INFO_LEN)()
    lib.tvs_info(info, _INFO_LEN)
    return Harness(lib, name, so_path, int(info[0]), int(info[1]), int(info[2]),
                   float(info[3]), float(info[4]), float(info[5]), float(info[6]),
                   law_state, has_law)


def _ptr(a: np.ndarray | None, ctype=_pd):
    return None if a is None else a.ctypes.data_as(ctype)


def _state(arr, argname: str, N: int, m: int) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.shape == (N * m,):
        a = a.reshape(N, m)
    if a.shape != (N, m):
        raise ValueError(f"{argname} must have shape ({N}, {m}), got {np.shape(arr)}")
    bad = np.nonzero(~np.isfinite(a).all(axis=1))[0]
    if bad.size:
        raise ValueError(f"{argname} is not finite for agent {int(bad[0]) + 1}")
    return np.ascontiguousarray(a)


def _gain(value, argname: str, positive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not math.isfinite(value) or value < 0 or (positive and value == 0):
        need = "> 0 (the implicit integrators divide by it)" if positive else ">= 0"
        raise ValueError(f"{argname} must be a finite number {need}, got {value!r}")
    return float(value)


def _dynamics_id(dynamics) -> int:
    table = {1: 1, 2: 2, "single": 1, "double": 2}
    if dynamics not in table:
        raise ValueError(f"dynamics must be 'single'/'double' (or 1/2), got {dynamics!r}")
    return table[dynamics]


def check_run_args(t_end, dt, record_every, integrator) -> tuple[float, float, int]:
    """Shared validation (also used by the reference)."""
    for argname, val in (("t_end", t_end), ("dt", dt)):
        if not isinstance(val, (int, float, np.floating, np.integer)) or not math.isfinite(val) \
                or val <= 0:
            raise ValueError(f"{argname} must be a finite number > 0, got {val!r}")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) \
            or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    return float(t_end), float(dt), int(record_every)


def simulate(lib: Harness, x0, v0, t_end: float, dt: float, record_every: int = 1,
             integrator: str = "euler", R: float | None = None, dynamics=None, *,
             collision_tol: float | None = None,
             edge_capacity: int | None = None, progress: bool = False,
             alpha: float | None = None, beta: float | None = None,
             params=None) -> Trajectory:
    """Run the closed loop of `lib` from x0 (N, m) [and v0 (N, m), double integrator].

    R and dynamics default to the values compiled into the library; if given they must
    match it (the potential's barrier sits at the compiled NAME_R).  v0 = None means
    zero initial velocities (double integrator); it must be None for the single
    integrator.  collision_tol defaults to 1e-9 * NAME_D.

    Raises ValueError for invalid arguments and for starts the theorems exclude
    (coincident agents, disconnected initial graph).  A run that fails on the way
    (collision, lost initial edge, non-finite value) is not an exception: it comes back
    with `status`, `failure_time`, `failure_agents` and `message` set.

    alpha, beta: gains given at run time (``RunArgs.gains``) instead of the
    NAME_ALPHA, NAME_BETA compiled into the controller (one library for a gain sweep);
    None keeps the compiled value.  With "euler" the harness assembles u from NAME_phi
    and NAME_potential_grad exactly as NAME_control does, so the compiled values
    reproduce the default run bit for bit.

    params: a ``NAME_params`` (a ctypes Structure, e.g.
    ``CompiledController(...).with_params(beta=3.0, w=[...]).params``) for a controller
    generated with run-time parameters (the default): every constant of the run (alpha,
    beta, tau, R, d_ij, cost parameters) is taken from it (``RunArgs.params``); R is
    then params.R.  None: the spec's values (NAME_params_default).
    """
    if not isinstance(lib, Harness):
        raise ValueError(f"lib must be a Harness from load_harness, got {type(lib).__name__}")
    N, m = lib.N, lib.m
    t_end, dt, record_every = check_run_args(t_end, dt, record_every, integrator)
    dyn = lib.dynamics if dynamics is None else _dynamics_id(dynamics)
    if dyn != lib.dynamics:
        raise ValueError(f"dynamics={dynamics!r} but {lib.name} was generated for the "
                         f"{'single' if lib.dynamics == 1 else 'double'} integrator")
    if params is not None:
        if alpha is not None or beta is not None:
            raise ValueError("params: give the gains in params (alpha, beta fields), not both")
        if lib.lib.tvs_params_bytes() <= 0:
            raise ValueError(f"params: {lib.name} has its constants compiled in (generated with "
                             f"--constants compiled)")
        if not isinstance(params, C.Structure) or C.sizeof(params) != lib.lib.tvs_params_bytes():
            raise ValueError(f"params: expected a {lib.name}_params ctypes Structure of "
                             f"{lib.lib.tvs_params_bytes()} bytes, got {type(params).__name__}")
        if R is None:
            R = float(params.R)
        lib = dataclasses.replace(lib, R=float(params.R))
    if R is None:
        R = lib.R
    if not isinstance(R, (int, float, np.floating)) or not math.isfinite(R) or R <= 0:
        raise ValueError(f"R must be a finite number > 0, got {R!r}")
    if abs(R - lib.R) > 1e-12 * lib.R:
        raise ValueError(f"R={R!r} differs from the R={lib.R!r} compiled into {lib.name} "
                         f"(its potential's barrier is at NAME_R)")
    if collision_tol is None:
        tol = 1e-9 * lib.d
    else:
        if not math.isfinite(collision_tol) or collision_tol <= 0:
            raise ValueError(f"collision_tol must be a finite number > 0, got {collision_tol!r}")
        tol = float(collision_tol)
    gains = None
    if lib.law and params is None:   # a law's library: u from NAME_control_law, run-time gains
        if integrator != "euler":
            raise ValueError(f"integrator={integrator!r}: the law of {lib.name} runs with "
                             f"'euler' only (the implicit schemes discretise the paper's sgn)")
        alpha = lib.alpha if alpha is None else alpha
        beta = lib.beta if beta is None else beta
    if alpha is not None or beta is not None:
        gains = (_gain(lib.alpha if alpha is None else alpha, "alpha", False),
                 _gain(lib.beta if beta is None else beta, "beta", integrator != "euler"))
    x0a = _state(x0, "x0", N, m)
    if dyn == 2:
        v0a = np.zeros((N, m)) if v0 is None else _state(v0, "v0", N, m)
    else:
        if v0 is not None:
            raise ValueError("v0 must be None for the single integrator (no velocity state)")
        v0a = None

    nsteps = int(lib.lib.tvs_num_steps(t_end, dt))
    if nsteps < 1:
        raise ValueError(f"t_end/dt = {t_end / dt:g} steps is out of range")
    K = nsteps // record_every + 2
    npairs = min(max(1, N * (N - 1) // 2), 1 << 29)  # sim.c caps edge_cap at 2^29
    ecap = min(npairs, max(1024, 32 * N)) if edge_capacity is None else int(edge_capacity)
    if ecap < 1:
        raise ValueError(f"edge_capacity must be >= 1, got {edge_capacity!r}")

    rec = {f: np.empty((K, N, m) if f in ("x", "v") else K, dtype=kind)
           for f, (_, kind) in _RECORD_FIELDS.items()}
    if lib.law:
        rec["z"] = np.zeros((K, N, max(lib.law_state, 0)))
    out = Records(max_records=K, **{f: _ptr(arr, _pi64 if arr.dtype == np.int64 else _pd)
                                    for f, arr in rec.items()})
    args = RunArgs(n=N, m=m, dynamics=dyn, integrator=_INTEGRATOR_ID[integrator],
                   x0=_ptr(x0a), v0=_ptr(v0a), t_end=t_end, dt=dt, record_every=record_every,
                   R=float(R), collision_tol=tol, gains=gains is not None,
                   alpha=gains[0] if gains else 0.0, beta=gains[1] if gains else 0.0,
                   params=None if params is None else C.addressof(params))
    while True:
        args.edge_cap = ecap
        nbytes = int(lib.lib.tvs_work_size(C.byref(args)))
        if nbytes < 0:
            raise ValueError(f"cannot size a workspace for N={N}, m={m}, edge_capacity={ecap}")
        work = np.empty(nbytes, dtype=np.uint8)
        args.work, args.work_bytes = work.ctypes.data, nbytes
        start, cpu0 = time.perf_counter(), time.thread_time()
        rc = _call_with_progress(progress, nsteps, lambda: out.steps,
                                 lambda: lib.lib.tvs_run(C.byref(args), C.byref(out)))
        wall, cpu = time.perf_counter() - start, time.thread_time() - cpu0
        if rc == _ERR_CAPACITY and ecap < npairs:
            ecap = min(npairs, 4 * ecap)   # more neighbour pairs than expected: rerun
            continue
        break

    a, b = int(out.agent_a), int(out.agent_b)
    if rc < 0:
        raise _error(rc, lib, a, b, int(out.what), float(out.fail_value), tol, float(R), x0a)
    status = _STATUS[rc]
    q = int(out.records)
    steps = int(out.steps)
    agents: tuple[int, ...] = ()
    ftime = None
    if status != STATUS_OK:
        ftime = float(out.fail_time)
        agents = (a,) if status == STATUS_NONFINITE else (a, b)
    msg = failure_message(status, ftime if ftime is not None else float(rec["t"][q - 1]),
                          agents, float(out.fail_value), R=float(R), tol=tol,
                          what=int(out.what), steps=steps)
    law_z = rec.pop("z", None)
    extra_law = {} if law_z is None else {"law_state": law_z[:q]}
    return Trajectory(**{_RECORD_FIELDS[f][0]: arr[:q] for f, arr in rec.items()},
                      status=status, failure_time=ftime, failure_agents=agents, message=msg, steps=steps,
                      wall_seconds=wall, dynamics=dyn, integrator=integrator, dt=dt,
                      R=float(R), source=f"harness:{lib.name}",
                      extra={"n_initial_edges": int(out.n_init), "collision_tol": tol,
                             "edge_capacity": ecap, "gauss_seidel_sweeps": int(out.sweeps),
                             "gauss_seidel_capped_steps": int(out.capped),
                             "neighbour_list_builds": int(out.builds),
                             # CPU seconds of this thread in the C call (None: the call
                             # ran in a progress thread); bench.harness compares these
                             "cpu_seconds": None if progress else cpu, **extra_law})


PROGRESS_AFTER_S = 2.0   # show a progress bar only for runs longer than this


def _call_with_progress(progress: bool, nsteps: int, steps, call):
    """Run ``call`` (the C loop; ctypes releases the GIL) and, if ``progress``, show a
    tqdm bar on stderr once it has run PROGRESS_AFTER_S seconds, fed by ``steps()``, the
    step counter the C loop writes into Records.steps at every record."""
    if not progress:
        return call()
    import threading
    from tqdm import tqdm
    box: dict = {}
    th = threading.Thread(target=lambda: box.__setitem__("rc", call()), daemon=True)
    th.start()
    th.join(PROGRESS_AFTER_S)
    if th.is_alive():
        with tqdm(total=nsteps, unit="step", unit_scale=True, desc="simulating", leave=False) as bar:
            while th.is_alive():
                th.join(0.25)
                bar.update(max(0, int(steps()) - bar.n))
            bar.update(max(0, nsteps - bar.n))
    th.join()
    return box["rc"]


def _error(rc: int, lib: Harness, a: int, b: int, what: int, value: float, tol: float,
           R: float, x0: np.ndarray) -> Exception:
    if rc == _ERR_COINCIDENT:
        return coincident_error(a, b, value, tol)
    if rc == _ERR_DISCONNECTED:
        comps = None
        if lib.N <= 100:
            comps = components(adjacency(x0, R))
        return disconnected_error(a, b, what, R, comps)
    if rc == _ERR_NONFINITE_INPUT:
        return ValueError(f"{'v0' if what == 1 else 'x0'} is not finite for agent {a}")
    if rc == _ERR_DIMS:
        return ValueError(f"state shape does not match {lib.name}: N={lib.N}, m={lib.m}")
    if rc == _ERR_DYNAMICS:
        return ValueError(f"dynamics does not match {lib.name}")
    if rc == _ERR_CAPACITY:
        return RuntimeError("neighbour edge capacity exhausted at all pairs (internal error)")
    return RuntimeError(f"tvs_run returned error code {rc} (internal error in {lib.path})")


def control_loop(lib: Harness, x, v=None, t: float = 0.0, reps: int = 1,
                 dt: float = 1e-4, clock: str = "wall") -> tuple[np.ndarray, float]:
    """NAME_control for every agent at (t + r dt, x, v), r < `reps`, in C (tvs_control_loop),
    with the neighbours of x (r < R, ascending j, all initial: the pairs of a start);
    returns u (N, m) of the last repetition and the seconds of the C call, wall clock or
    (``clock="cpu"``) this thread's CPU time.  The
    controller-only work of one harness step, without neighbour search or records:
    bench.harness times it as the limit."""
    x = _state(x, "x", lib.N, lib.m)
    v = np.zeros_like(x) if v is None else _state(v, "v", lib.N, lib.m)
    ii, jj, deg = [], [], np.zeros(lib.N, np.intc)
    for a in range(0, lib.N, 256):                  # blocks of rows: memory O(256 N)
        r = np.linalg.norm(x[a:a + 256, None, :] - x[None, :, :], axis=-1)
        near = r < lib.R
        near[np.arange(near.shape[0]), np.arange(a, a + near.shape[0])] = False
        bi, bj = np.nonzero(near)                   # row-major: i ascending, then j
        ii.append(bi + a)
        jj.append(bj)
        deg[a:a + 256] = near.sum(axis=1)
    ii, jj = np.concatenate(ii), np.concatenate(jj)
    ptr = np.ascontiguousarray(np.concatenate([[0], np.cumsum(deg)]), np.intc)
    nbr = np.ascontiguousarray(jj + 1, np.intc)
    rel_x = np.ascontiguousarray(x[ii] - x[jj])
    rel_v = np.ascontiguousarray(v[ii] - v[jj])
    init = np.ones(len(ii), np.intc)
    u = np.zeros_like(x)
    pi = C.POINTER(C.c_int)
    if clock not in ("wall", "cpu"):
        raise ValueError(f"clock must be 'wall' or 'cpu', got {clock!r}")
    timer = time.perf_counter if clock == "wall" else time.thread_time
    start = timer()
    rc = lib.lib.tvs_control_loop(lib.N, lib.m, float(t), float(dt), _ptr(x), _ptr(v),
                                  _ptr(ptr, pi), _ptr(nbr, pi), _ptr(rel_x), _ptr(rel_v), _ptr(init, pi),
                                  int(reps), _ptr(u))
    wall = timer() - start
    if rc != 0:
        raise ValueError(f"tvs_control_loop failed ({rc})")
    return u, wall
