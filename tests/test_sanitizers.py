"""Generated C under AddressSanitizer + UndefinedBehaviorSanitizer, and the simulation
harness under valgrind (issue 8).

The controllers of both backends (both paper specs and a non-quadratic m = 3 cost) are
compiled with ``-fsanitize=address,undefined -fno-sanitize-recover=all -g`` and the
strict warning flags, together with a small C driver that reads commands from stdin,
calls one NAME_* function on exactly-sized heap buffers and prints the outputs as hex
floats.  Hypothesis feeds it random inputs, non-finite ones included (NaN, ±inf, huge
values, zero rel vectors, i out of range, n = 0 with NULL arrays, NULL v for the single
integrator).  Every run must end with exit 0 and no sanitizer report, and the outputs
must follow what the generated headers document.  The harness (sim.c) is run the same
way through a C driver, and once under valgrind memcheck.  Everything is compiled with
gcc and, when it is installed, with clang too.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from common import spec_text
from verify.sim.harness.build import SIM_C, STRICT_CFLAGS

ROOT = Path(__file__).resolve().parents[1]
# -O0: the sanitizers need no optimisation and sim.c compiles 3x faster than at -O1
# float-cast-overflow: part of clang's "undefined", not of gcc's (the harness casts
# cell coordinates to int).  float-divide-by-zero stays off: the generated code relies
# on IEEE division (Annex F) to propagate inf/NaN, as its headers document.
SAN = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-g",
       "-O0", "-fno-omit-frame-pointer")
STRICT = tuple(f for f in STRICT_CFLAGS if f != "-O2")
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:exitcode=86",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=87"}
COMPILERS = ["gcc"] + (["clang"] if shutil.which("clang") else [])

NQ3 = spec_text(name="nq3", dynamics="double", agents=4, state=["x", "y", "z"],
                cost="(x - i*sin(t))**2 + (y - cos(t))**2 + z**2 + 0.1*x**4 + exp(0.1*(x + y + z))",
                alpha=1.0, beta=2.0, radius=5.0, spacing=0.5)

DRIVER = r'''
/* reads commands from stdin, calls one NAME_* function per command on heap buffers of
 * exactly the documented size (so ASan sees any out-of-bounds access) */
#include <stdio.h>
#include <stdlib.h>
#include TVS_HEADER
#define CAT_(a, b) a##_##b
#define CAT(a, b) CAT_(a, b)
#define F(x) CAT(TVS_NAME, x)
#define M CAT(TVS_UNAME, M)
/* run-time parameters (the default form, codegen/c/params.py): the spec's values from
 * NAME_params_default() (d_ij by the rows' ids); the compiled-in form takes none */
#define RT CAT(TVS_UNAME, PARAMS_RUNTIME)
#if RT
static F(params) prm;
#define PA &prm,
#define RDA , prm.R, F(pair_spacing)(&prm, 1, 2)
#else
#define PA
#define RDA
#endif

static double rd(void) { char tok[80]; if (scanf("%79s", tok) != 1) exit(3); return strtod(tok, NULL); }
static long rdi(void) { long v; if (scanf("%ld", &v) != 1) exit(3); return v; }
static double *vec(long n) {
    double *p; long k;
    if (n <= 0) return NULL;
    p = malloc(sizeof(double) * (size_t)n);
    if (!p) exit(4);
    for (k = 0; k < n; ++k) p[k] = rd();
    return p;
}
static double *outbuf(long n) { double *p = malloc(sizeof(double) * (size_t)n); if (!p) exit(4); return p; }
static void put(const double *a, long n) { long k; for (k = 0; k < n; ++k) printf(" %a", a[k]); printf("\n"); }

int main(void) {
    char cmd[8];
#if RT
    prm = F(params_default)();
#endif
    while (scanf("%7s", cmd) == 1) {
        int i = 0, initial;
        double t = 0.0, *x = NULL, *v = NULL, *o;
        if (cmd[0] == 'G' || cmd[0] == 'H' || cmd[0] == 'P' || cmd[0] == 'S' || cmd[0] == 'C') {
            i = (int)rdi(); t = rd(); x = vec(M);
        }
        if (cmd[0] == 'P' || cmd[0] == 'S' || cmd[0] == 'C') { if (rdi()) v = vec(M); }
        switch (cmd[0]) {
        case 'G': o = outbuf(M); F(grad)(PA i, t, x, o); put(o, M); free(o); break;
        case 'H': o = outbuf(M * M); F(hessian)(PA i, t, x, o); put(o, M * M); free(o); break;
        case 'P': o = outbuf(M); F(phi)(PA i, t, x, v, o); put(o, M); free(o); break;
        case 'S': o = outbuf(M); F(S)(PA i, t, x, v, o); put(o, M); free(o); break;
        case 'V': { double *rel; initial = (int)rdi(); rel = vec(M);
                    printf(" %a\n", F(potential)(rel, initial RDA)); free(rel); break; }
        case 'W': { double *rel; initial = (int)rdi(); rel = vec(M); o = outbuf(M);
                    F(potential_grad)(rel, initial RDA, o); put(o, M); free(o); free(rel); break; }
        case 'C': {
            long n = rdi(), k, rows = n > 0 ? n : 0;
            double *rx = vec(rows * M), *rv = NULL; int *ini = NULL, *nbr = NULL;
            if (rdi()) rv = vec(rows * M);
            if (rows) { ini = malloc(sizeof(int) * (size_t)rows); if (!ini) exit(4);
                        nbr = malloc(sizeof(int) * (size_t)rows); if (!nbr) exit(4);
                        for (k = 0; k < rows; ++k) {
                            ini[k] = (int)rdi();
                            nbr[k] = (int)(k % CAT(TVS_UNAME, N)) + 1;   /* agent ids j */
                        } }
            o = outbuf(M);
            { F(agent) ag; F(neighbours) nb;
              ag.i = i; ag.t = t; ag.x = x; ag.v = v;
              nb.n = (int)n; nb.ids = nbr; nb.rel_x = rx; nb.rel_v = rv; nb.initial = ini;
              F(control)(PA &ag, &nb, o); }
            put(o, M);
            free(o); free(rx); free(rv); free(ini); free(nbr); break; }
        default: return 2;
        }
        free(x); free(v);
    }
    return 0;
}
'''

SIM_DRIVER = r'''
/* one closed-loop run of sim.c from stdin: dynamics integrator n t_end dt record_every
 * edge_cap then x0 (n*M) and v0 (n*M, double) */
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include "sim.h"
#include TVS_HEADER
#define CAT_(a, b) a##_##b
#define CAT(a, b) CAT_(a, b)
#define M CAT(TVS_UNAME, M)

static double rd(void) { char tok[80]; if (scanf("%79s", tok) != 1) exit(3); return strtod(tok, NULL); }

int main(void) {
    int dyn, integ, n, rc;
    long ecap_l, rec_every_l;
    double t_end, dt, *x0, *v0 = NULL;
    int64_t steps, maxrec, ecap, wbytes, k;
    tvs_run_args a = {0};
    tvs_records r = {0};
    void *work;
    double *rt, *rx, *rv, *md, *W, *W1, *phi, *pp;
    int64_t *el, *sw, *ed;
    if (scanf("%d %d %d", &dyn, &integ, &n) != 3) return 3;
    t_end = rd(); dt = rd();
    if (scanf("%ld %ld", &rec_every_l, &ecap_l) != 2) return 3;
    ecap = ecap_l;
    x0 = malloc(sizeof(double) * (size_t)n * M);
    for (k = 0; k < (int64_t)n * M; ++k) x0[k] = rd();
    if (dyn == 2) { v0 = malloc(sizeof(double) * (size_t)n * M);
                    for (k = 0; k < (int64_t)n * M; ++k) v0[k] = rd(); }
    steps = tvs_num_steps(t_end, dt);
    if (steps < 0) steps = 0;
    maxrec = steps / (rec_every_l > 0 ? rec_every_l : 1) + 3;
    a.n = n; a.m = M; a.dynamics = dyn; a.integrator = integ; a.x0 = x0; a.v0 = v0;
    a.t_end = t_end; a.dt = dt; a.record_every = rec_every_l; a.R = CAT(TVS_UNAME, R);
    a.collision_tol = 0.0; a.edge_cap = ecap;
    wbytes = tvs_work_size(&a);
    work = malloc(wbytes > 0 ? (size_t)wbytes : 1);
    rt = malloc(sizeof(double) * (size_t)maxrec);
    rx = malloc(sizeof(double) * (size_t)(maxrec * n * M));
    rv = malloc(sizeof(double) * (size_t)(maxrec * n * M));
    md = malloc(sizeof(double) * (size_t)maxrec); W = malloc(sizeof(double) * (size_t)maxrec);
    W1 = malloc(sizeof(double) * (size_t)maxrec); phi = malloc(sizeof(double) * (size_t)maxrec);
    pp = malloc(sizeof(double) * (size_t)maxrec);
    el = malloc(sizeof(int64_t) * (size_t)maxrec); sw = malloc(sizeof(int64_t) * (size_t)maxrec);
    ed = malloc(sizeof(int64_t) * (size_t)maxrec);
    a.work = work; a.work_bytes = wbytes > 0 ? wbytes : 0;
    r.max_records = maxrec; r.t = rt; r.x = rx; r.v = rv; r.min_dist = md; r.edges_lost = el;
    r.W = W; r.W1 = W1; r.max_phi_l1 = phi; r.pi_phi = pp; r.switches = sw; r.edges = ed;
    rc = tvs_run(&a, &r);
    printf("rc %d records %ld steps %ld a %ld b %ld\n", rc, (long)r.records, (long)r.steps,
           (long)r.agent_a, (long)r.agent_b);
    free(x0); free(v0); free(work); free(rt); free(rx); free(rv); free(md); free(W); free(W1);
    free(phi); free(pp); free(el); free(sw); free(ed);
    return 0;
}
'''


def _harness_case(c) -> bool:
    """The harness is built with one controller per backend and dynamics."""
    return (c.name, c.backend) in (("paper_single", "sympy"), ("paper_double", "casadi"),
                                   ("nq3", "sympy"))


class _Cases:
    __contains__ = staticmethod(_harness_case)


HARNESS_CASES = _Cases()


@dataclass(frozen=True)
class Controller:
    name: str
    backend: str
    folder: Path
    N: int
    m: int
    dynamics: int   # 1 single, 2 double
    R: float
    d: float


@pytest.fixture(scope="module")
def controllers(tmp_path_factory) -> list[Controller]:
    from codegen.emit import generate
    from symbolic.derive import derive
    from symbolic.spec import parse_spec

    out = []
    for ex in ("paper_single", "paper_double"):
        for backend in ("sympy", "casadi"):
            dyn = 1 if ex == "paper_single" else 2
            out.append(Controller(ex, backend, ROOT / "generated" / ex / backend, 6, 2, dyn, 5.0, 0.5))
    der = derive(parse_spec(NQ3))
    base = tmp_path_factory.mktemp("nq3")
    for backend in ("sympy", "casadi"):
        generate(der, base / backend, backend=backend)
        out.append(Controller("nq3", backend, base / backend, 4, 3, 2, 5.0, 0.5))
    return out


def _cc(cc: str, args: list, what: str) -> None:
    cmd = [cc, *args]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{what}: {' '.join(cmd)}\n{proc.stderr}"
    assert proc.stderr == "", f"{what}: warnings\n{proc.stderr}"   # no warnings either


def _defs(c: Controller) -> list[str]:
    return [f"-DTVS_NAME={c.name}", f"-DTVS_UNAME={c.name.upper()}",
            f'-DTVS_HEADER="{c.name}.h"', f"-I{c.folder}",
            f"-I{SIM_C.parent}"]


def build_all(controllers, work: Path, flags, compilers, with_sim, with_driver=True) -> dict:
    """Compile every controller once per compiler, then link the command driver and
    (for ``with_sim(c)``) the harness driver against it; two jobs at a time."""
    (work / "driver.c").write_text(DRIVER)
    (work / "simdrv.c").write_text(SIM_DRIVER)
    jobs, links = [], []
    for cc in compilers:
        for c in controllers:
            tag = f"{cc}_{c.name}_{c.backend}"
            ctrl = work / f"{tag}.o"
            jobs.append((cc, [*STRICT, *flags, *_defs(c), "-c", str(c.folder / f"{c.name}.c"),
                              "-o", str(ctrl)], tag))
            if with_driver:
                jobs.append((cc, [*STRICT, *flags, *_defs(c), "-c", str(work / "driver.c"),
                                  "-o", str(work / f"{tag}.drv.o")], tag))
                links.append((("drv", cc, c.name, c.backend), cc, [work / f"{tag}.drv.o", ctrl],
                              work / f"drv_{tag}"))
            if with_sim(c):
                jobs.append((cc, [*STRICT, *flags, *_defs(c), "-c", str(SIM_C),
                                  "-o", str(work / f"{tag}.sim.o")], tag))
                jobs.append((cc, [*STRICT, *flags, *_defs(c), "-c", str(work / "simdrv.c"),
                                  "-o", str(work / f"{tag}.simdrv.o")], tag))
                links.append((("sim", cc, c.name, c.backend), cc,
                              [work / f"{tag}.sim.o", work / f"{tag}.simdrv.o", ctrl],
                              work / f"sim_{tag}"))
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda j: _cc(*j), jobs))
        list(pool.map(lambda ln: _cc(ln[1], [*flags, *map(str, ln[2]), "-o", str(ln[3]), "-lm"],
                                     str(ln[0])), links))
    return {key: exe for key, _, _, exe in links}


@pytest.fixture(scope="module")
def executables(controllers, tmp_path_factory) -> dict:
    """("drv" | "sim", compiler, name, backend) -> sanitized executable."""
    return build_all(controllers, tmp_path_factory.mktemp("san"), SAN, COMPILERS, HARNESS_CASES.__contains__)


@pytest.fixture(scope="module")
def drivers(executables) -> dict:
    return {k[1:]: v for k, v in executables.items() if k[0] == "drv"}


@pytest.fixture(scope="module")
def sim_drivers(executables) -> dict:
    return {k[1:]: v for k, v in executables.items() if k[0] == "sim"}


def run_driver(exe: Path, lines: list[str]) -> list[list[float]]:
    proc = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True,
                          text=True, env={**os.environ, **SAN_ENV}, timeout=300)
    assert proc.returncode == 0 and proc.stderr == "", \
        f"{exe.name}: exit {proc.returncode}\n{proc.stderr[-6000:]}\ninput:\n" + "\n".join(lines[:20])
    out = [[float.fromhex(tok) for tok in line.split()] for line in proc.stdout.splitlines()]
    assert len(out) == len(lines)
    return out


# ---------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------

NONFINITE = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0, 1e154]
any_double = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(NONFINITE))
moderate = st.floats(-50.0, 50.0)


def h(v: float) -> str:
    return float(v).hex()


@dataclass(frozen=True)
class Cmd:
    kind: str
    i: int
    t: float
    x: tuple
    v: tuple | None
    rel: tuple = ()          # n*m (control) or m (potential)
    rel_v: tuple | None = None
    initial: tuple = ()
    n: int = 0

    def line(self) -> str:
        if self.kind in ("V", "W"):
            return f"{self.kind} {self.initial[0]} " + " ".join(map(h, self.rel))
        parts = [self.kind, str(self.i), h(self.t), *map(h, self.x)]
        if self.kind in ("P", "S", "C"):
            parts += ["0"] if self.v is None else ["1", *map(h, self.v)]
        if self.kind == "C":
            parts += [str(self.n), *map(h, self.rel)]
            parts += ["0"] if self.rel_v is None else ["1", *map(h, self.rel_v)]
            parts += [str(k) for k in self.initial]
        return " ".join(parts)


@st.composite
def commands(draw, c: Controller, finite: bool = False):
    num = moderate if finite else any_double
    kind = draw(st.sampled_from("GHPSVWC"))
    m = c.m
    i = draw(st.integers(1, c.N)) if finite else draw(
        st.one_of(st.integers(1, c.N), st.sampled_from([0, -1, c.N + 1, 2 ** 31 - 1, -2 ** 31])))
    t = draw(st.floats(0.0, 100.0)) if finite else draw(any_double)
    x = tuple(draw(st.lists(num, min_size=m, max_size=m)))
    # NULL v is documented for the single integrator only
    v = None if c.dynamics == 1 and draw(st.booleans()) else tuple(
        draw(st.lists(num, min_size=m, max_size=m)))
    if kind in ("V", "W"):
        if finite:   # 0.05 R < r < 0.95 R
            r = draw(st.floats(0.05 * c.R, 0.95 * c.R))
            dirn = draw(st.lists(st.floats(-1, 1), min_size=m, max_size=m).filter(
                lambda a: sum(e * e for e in a) > 1e-3))
            nrm = math.sqrt(sum(e * e for e in dirn))
            rel = tuple(r * e / nrm for e in dirn)
        else:
            rel = tuple(draw(st.one_of(st.lists(any_double, min_size=m, max_size=m),
                                       st.just([0.0] * m))))
        return Cmd(kind, 0, 0.0, (), None, rel, None, (draw(st.sampled_from([0, 1, -7])),))
    n = 0
    rel, rel_v, initial = (), None, ()
    if kind == "C":
        n = draw(st.integers(0, 4)) if finite else draw(st.sampled_from([0, 0, -3, 1, 2, 5]))
        rows = max(n, 0)
        if finite:
            rel = tuple(draw(st.lists(st.floats(0.2, 1.5), min_size=rows * m, max_size=rows * m)))
        else:
            rel = tuple(draw(st.lists(st.one_of(any_double, st.just(0.0)),
                                      min_size=rows * m, max_size=rows * m)))
        if c.dynamics == 2:   # rel_v is read for the double integrator; NULL allowed for n <= 0
            rel_v = (None if rows == 0 and draw(st.booleans()) else
                     tuple(draw(st.lists(num, min_size=rows * m, max_size=rows * m))))
        elif draw(st.booleans()):
            rel_v = tuple(draw(st.lists(num, min_size=rows * m, max_size=rows * m)))
        initial = tuple(draw(st.lists(st.sampled_from([0, 1, 2, -1]), min_size=rows,
                                      max_size=rows)))
    if c.dynamics == 2 and kind in ("P", "S", "C") and v is None:
        v = tuple(draw(st.lists(num, min_size=m, max_size=m)))
    return Cmd(kind, i, t, x, v, rel, rel_v, initial, n)


def expected_len(cmd: Cmd, m: int) -> int:
    return {"G": m, "H": m * m, "P": m, "S": m, "V": 1, "W": m, "C": m}[cmd.kind]


def check_documented(c: Controller, cmds: list[Cmd], outs: list[list[float]], far: float):
    """What the generated headers document for non-finite and out-of-range input."""
    for cmd, o in zip(cmds, outs):
        assert len(o) == expected_len(cmd, c.m), (cmd, o)
        if cmd.kind in "GHPSC" and not 1 <= cmd.i <= c.N:
            # "For i outside that range every output element is NaN"
            assert all(math.isnan(e) for e in o), (c, cmd.line(), o)
        elif cmd.kind == "S" and c.dynamics == 1:
            assert o == [0.0] * c.m, (c, cmd.line(), o)   # "zeros (S_i is a double-integrator term)"
        if cmd.kind == "W" and cmd.initial[0] == 0 and any(math.isnan(e) for e in cmd.rel):
            assert o == [0.0] * c.m, (c, cmd.line(), o)   # "non-initial gradient at NaN rel is 0"
        if cmd.kind == "V" and cmd.initial[0] == 0 and any(math.isnan(e) for e in cmd.rel):
            assert o[0] == far, (c, cmd.line(), o)        # value V(R): last branch
        if cmd.kind in ("V", "W") and all(e == 0 for e in cmd.rel):
            # rel = 0 (coincident agents, r = 0 where V is singular): not finite
            assert not all(math.isfinite(e) for e in o), (c, cmd.line(), o)
        if cmd.kind == "C" and 1 <= cmd.i <= c.N:
            nanin = (math.isnan(cmd.t) or any(math.isnan(e) for e in cmd.x)
                     or (c.dynamics == 2 and any(math.isnan(e) for e in (cmd.v or ()) + (cmd.rel_v or ()))))
            if nanin:  # "A NaN in x, v, t or rel_v (double) ... makes u NaN"
                assert any(math.isnan(e) for e in o), (c, cmd.line(), o)


def _far_value(exe: Path, c: Controller) -> float:
    rel = [0.0] * c.m
    rel[0] = 2.0 * c.R
    return run_driver(exe, [Cmd("V", 0, 0, (), None, tuple(rel), None, (0,)).line()])[0][0]


# ---------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------

CASES = [(cc, ex, b) for cc in COMPILERS for ex in ("paper_single", "paper_double", "nq3")
         for b in ("sympy", "casadi")]


def test_clang_is_used_when_installed():
    assert COMPILERS[0] == "gcc"
    assert ("clang" in COMPILERS) == (shutil.which("clang") is not None)


@pytest.mark.parametrize("cc, ex, backend", CASES, ids=["-".join(c) for c in CASES])
@settings(max_examples=12, deadline=None)
@given(data=st.data())
def test_hostile_inputs_under_sanitizers(controllers, drivers, cc, ex, backend, data):
    c = next(k for k in controllers if k.name == ex and k.backend == backend)
    exe = drivers[cc, ex, backend]
    cmds = data.draw(st.lists(commands(c), min_size=20, max_size=60))
    cmds.append(Cmd("C", 1, 0.0, (0.0,) * c.m, None if c.dynamics == 1 else (0.0,) * c.m,
                    (), None, (), 0))   # n = 0, NULL rel_x / rel_v / initial
    outs = run_driver(exe, [k.line() for k in cmds])
    check_documented(c, cmds, outs, _far_value(exe, c))


@pytest.mark.parametrize("ex", ["paper_single", "paper_double", "nq3"])
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_finite_inputs_finite_and_backends_agree(controllers, drivers, ex, data):
    """Moderate finite inputs (0 < r < R) give finite outputs, the same from both
    backends (both built with sanitizers by every compiler)."""
    cs = {k.backend: k for k in controllers if k.name == ex}
    cmds = data.draw(st.lists(commands(cs["sympy"], finite=True), min_size=10, max_size=30))
    lines = [k.line() for k in cmds]
    results = [run_driver(drivers[cc, ex, b], lines) for cc in COMPILERS for b in ("sympy", "casadi")]
    for cmd, *vals in zip(cmds, *results):
        for vs in vals:
            assert all(math.isfinite(e) for e in vs), (ex, cmd.line(), vs)
        ref = vals[0]
        for vs in vals[1:]:
            for a, b in zip(ref, vs):
                assert abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b)), (ex, cmd.line(), ref, vs)


# --- the harness -------------------------------------------------------------


def sim_input(c: Controller, integ: int, x0, v0, t_end=0.2, dt=1e-3, rec=10, ecap=64) -> str:
    parts = [str(c.dynamics), str(integ), str(len(x0) // c.m), h(t_end), h(dt), str(rec), str(ecap)]
    parts += list(map(h, x0))
    if c.dynamics == 2:
        parts += list(map(h, v0))
    return " ".join(parts) + "\n"


def run_sim(exe: Path, text: str, prefix=()) -> dict:
    proc = subprocess.run([*prefix, str(exe)], input=text, capture_output=True, text=True,
                          env={**os.environ, **SAN_ENV}, timeout=600)
    assert proc.returncode == 0, f"{exe.name}: exit {proc.returncode}\n{proc.stderr[-6000:]}"
    if not prefix:
        assert proc.stderr == "", proc.stderr[-6000:]
    tok = proc.stdout.split()
    return {tok[k]: int(tok[k + 1]) for k in range(0, len(tok), 2)}


def _line(c: Controller, spacing: float):
    """N agents on a line, spacing apart (connected and collision-free if < R)."""
    x = []
    for k in range(c.N):
        x += [k * spacing] + [0.1 * k] * (c.m - 1)
    return x


@settings(max_examples=8, deadline=None)
@given(data=st.data())
def test_harness_under_sanitizers(controllers, sim_drivers, data):
    key = data.draw(st.sampled_from(sorted(sim_drivers)))
    c = next(k for k in controllers if (k.name, k.backend) == key[1:])
    exe = sim_drivers[key]
    integ = data.draw(st.sampled_from([0, 1, 2]))
    jitter = data.draw(st.lists(st.floats(-0.3, 0.3), min_size=c.N * c.m, max_size=c.N * c.m))
    x0 = [a + b for a, b in zip(_line(c, 1.2), jitter)]
    v0 = data.draw(st.lists(st.floats(-2, 2), min_size=c.N * c.m, max_size=c.N * c.m))
    # large steps make the explicit schemes blow up: huge, then non-finite states
    dt = data.draw(st.sampled_from([1e-3, 0.05, 0.5, 3.0]))
    out = run_sim(exe, sim_input(c, integ, x0, v0, t_end=100 * dt, dt=dt))
    assert out["rc"] >= 0 and out["records"] >= 2, out


@pytest.mark.parametrize("case, rc", [("nan", -8), ("inf", -8), ("coincident", -6),
                                      ("disconnected", -7), ("capacity", -5), ("dt", -3)])
def test_harness_refusals_under_sanitizers(controllers, sim_drivers, case, rc):
    """Bad starts are refused with their error code, with no sanitizer report."""
    for key, exe in sim_drivers.items():
        c = next(k for k in controllers if (k.name, k.backend) == key[1:])
        x0, v0 = _line(c, 1.0), [0.0] * (c.N * c.m)
        kw = {}
        if case == "nan":
            x0[3] = math.nan
        elif case == "inf":
            v0[0] = math.inf
            if c.dynamics == 1:
                x0[0] = -math.inf
        elif case == "coincident":
            x0[c.m:2 * c.m] = x0[:c.m]
        elif case == "disconnected":
            x0 = _line(c, 1.0 * c.R)
        elif case == "capacity":
            x0 = [0.01 * k for k in range(c.N * c.m)]
            x0 = [(k % c.N) * 0.1 + 0.001 * k for k in range(c.N * c.m)]
            kw["ecap"] = 1
        elif case == "dt":
            kw["dt"] = -1.0
        out = run_sim(exe, sim_input(c, 0, x0, v0, **kw))
        assert out["rc"] == rc, (key, case, out)


def test_harness_under_valgrind(controllers, tmp_path):
    """Short runs under memcheck, one per integrator: no errors, no definite leaks."""
    valgrind = shutil.which("valgrind")
    assert valgrind, "valgrind is required for this test"
    picks = {("paper_single", "sympy"): (0,), ("paper_double", "casadi"): (1, 2)}
    cs = [c for c in controllers if (c.name, c.backend) in picks]
    exes = build_all(cs, tmp_path, ("-g", "-O1"), ["gcc"], lambda c: True, with_driver=False)
    for c in cs:
        for integ in picks[c.name, c.backend]:
            out = run_sim(exes["sim", "gcc", c.name, c.backend],
                          sim_input(c, integ, _line(c, 1.0), [0.1] * (c.N * c.m),
                                    t_end=0.02, dt=1e-3, rec=5),
                          prefix=(valgrind, "--tool=memcheck", "--error-exitcode=1",
                                  "--leak-check=full", "--errors-for-leak-kinds=definite",
                                  "--quiet"))
            assert out["rc"] == 0 and out["steps"] == 20, (c.name, integ, out)
