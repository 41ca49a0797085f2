"""First-result latency and peak memory over a corpus of user-like specs.

    python -m bench.latency [--specs 30] [--quick] [--timeout 300] [--no-write] [--dense-only]

The corpus: ``--specs`` problems drawn with fixed seeds from tvswarm's own Hypothesis
strategies (:func:`verify.testing.strategies.problems` with
:func:`~verify.testing.strategies.costs_outside_class`), over non-quadratic atoms
(softplus, log-cosh, log-sum-exp, Huber-like sqrt(1 + u²), exp, quartic, cosh), each
with per-agent coefficients (the agent index i), state dimension m = 1..3, N = 2..10,
single and double integrators alternating.  The spec files are written next to the
results (``bench/latency_specs/``) so any row can be rerun by hand.

For every spec, each command runs in its own process (``python -m verify.cli``) and is
timed to its **first result**:

* ``derive SPEC`` (checks included, default budget): until every term is printed (the
  terms come first, the assumption verdicts after them); the table also gives the time
  until it exits, checks done;
* ``simulate SPEC --t-end 1``: until its summary table is printed (then it draws plots);
* ``check SPEC`` (default budget): until the assumption verdicts are printed, its first
  result; the process is then stopped (the proof steps would run to the budget);
* ``compare SPEC --laws L --t-end 1`` (proofs, default budget), L = paper,pairwise,extension
  for a single integrator and paper,boundary-tanh,adaptive for a double: until it exits.

and its peak RSS (``os.wait4``: the process and the children it waited for).  A
command that exits 2 (a spec refused with a diagnosis) has given its first result.
Each result table goes to bench/results.md, section "## Latency corpus", with the worst
case of each column against its target and the previous run's worst cases (the trend).
"""

from __future__ import annotations

import argparse
import math
import datetime as _dt
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results.md"
SPECS_DIR = ROOT / "bench" / "latency_specs"
SECTION = "## Latency corpus"

#: non-quadratic atoms of one coordinate u = x_k - c_k(t), each with a per-agent
#: coefficient through {i}; every one strongly convex in u
ATOMS: dict[str, str] = {
    "softplus": "log(1 + exp({U})) + {i}*{U}**2/4",
    "log-cosh": "log(cosh({U})) + {i}*{U}**2/4",
    "log-sum-exp": "log(exp({U}) + exp(-{U}/2)) + {U}**2/(2*{i})",
    "huber": "sqrt(1 + {U}**2) + (1 + {i})*{U}**2/4",
    "exp": "exp({U}/2) + {i}*{U}**2/4",
    "quartic": "{U}**2 + {i}*{U}**4/8",
    "cosh": "cosh({U}) + {i}*{U}**2/2",
}

#: targets (seconds, MB) of the worst case over the corpus
TARGETS = {"derive": 5.0, "simulate": 10.0, "compare": 60.0, "rss_mb": 2048.0, "dense24": 10.0}


@dataclass
class Timed:
    seconds: float | None          # to the first result (None: none within the timeout)
    total: float
    code: int | None
    rss_mb: float
    note: str = ""


@dataclass
class Row:
    name: str
    dynamics: str
    N: int
    m: int
    atoms: str
    results: dict[str, Timed] = field(default_factory=dict)


def _draw(strategy, seed: int):
    """One example of ``strategy`` for ``seed`` (public Hypothesis API: a ``@given``
    test under ``@seed``, no database, no shrinking; the last of four examples, since
    Hypothesis tries the simplest one first)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed
    box = []

    @hseed(seed)
    @settings(max_examples=4, database=None, phases=[Phase.generate], deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def grab(x):
        box.append(x)
    grab()
    return box[-1]


def corpus(n: int) -> list[tuple[str, str, object]]:
    """``n`` (name, spec text, (dynamics, N, m, atoms)) drawn with fixed seeds: the costs
    and the collision-free, connected start from the strategies, the gains fixed
    (α = 2, β = 20, τ = 1) as a user would start, dt resolving the sign terms."""
    from hypothesis import strategies as hst
    from verify.testing import strategies as S
    names = list(ATOMS)
    R, d = 5.0, 0.5
    out = []
    from symbolic.spec import SpecError
    for k in range(n):
        dyn = ("single", "double")[k % 2]
        m = 1 + k % 3
        wanted = 2 + (k * 5) % 9                 # 2..10
        pair = (names[k % len(names)], names[(k + 3) % len(names)])
        shapes = tuple(ATOMS[a] for a in pair)
        name = f"lat{k:02d}"
        # a per-agent cost is derived agent by agent, and the spec parser refuses
        # "derivation too large" past its work limit (in about a second): such a draw is
        # kept with fewer agents, and its row says so
        for N in range(wanted, 1, -1):
            @hst.composite
            def problem(draw, m=m, N=N, shapes=shapes):
                costs = draw(S.costs_outside_class(m, N, shapes=shapes))
                x0 = draw(S.initial_configurations(N, m, R, d, costs.xstar0()))
                return costs, x0
            costs, x0 = _draw(problem(), 1000 + k)
            beta = 20.0
            try:
                text = S.spec_text(dynamics=dyn, costs=costs, R=R, d=d, alpha=2.0, beta=beta,
                                   tau=1.0 if dyn == "single" else None, t_end=1.0,
                                   dt=S.resolving_dt(dyn, beta, N, m, d), positions=x0,
                                   x_box=S.default_x_box(costs, R, d), name=name,
                                   comments=[f"bench.latency corpus, seed {1000 + k}"])
            except SpecError as exc:
                if "derivation too large" not in str(exc):
                    raise
                continue
            break
        atoms = "+".join(sorted(set(pair)))
        if N != wanted:
            atoms += f" (N = {wanted} refused: derivation too large)"
        out.append((name, text, (dyn, N, m, atoms)))
    return out


def dense_derive(timeout: float) -> Timed:
    """``derive`` of the dense m = 24 quadratic (bench.specs.dense), checks included,
    default budget: until it exits."""
    from bench.specs import dense
    SPECS_DIR.mkdir(exist_ok=True)
    spec = SPECS_DIR / "dense24.toml"
    spec.write_text(dense(24), encoding="utf-8")
    return _run(["derive", str(spec)], "exit", timeout)


def _run(argv: list[str], first: str, timeout: float, stop_after_first: bool = False) -> Timed:
    """Run ``python -m verify.cli *argv``; time to the first line matching ``first`` on
    stdout or stderr ("exit": until it exits)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), TVSWARM_CACHE="off")
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "verify.cli", *argv], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    seen: list[float] = []
    pattern = re.compile(first) if first != "exit" else None

    def reader(stream):
        for line in stream:
            if pattern is not None and not seen and pattern.search(line):
                seen.append(time.monotonic() - start)
                if stop_after_first:
                    _kill(proc)
    threads = [threading.Thread(target=reader, args=(s,), daemon=True)
               for s in (proc.stdout, proc.stderr)]
    for t in threads:
        t.start()
    killer = threading.Timer(timeout, _kill, args=(proc,))
    killer.start()
    _, status, usage = os.wait4(proc.pid, 0)
    killer.cancel()
    total = time.monotonic() - start
    for t in threads:
        t.join(5)
    code = os.waitstatus_to_exitcode(status)
    proc.returncode = code
    rss = usage.ru_maxrss / 1024.0                 # kB on Linux
    if pattern is None:
        got = total if total < timeout else None
    else:
        got = seen[0] if seen else (total if code == 2 and total < timeout else None)
    note = "" if got is not None else (f"killed after {timeout:g} s" if total >= timeout
                                       else f"exit {code} before a result")
    return Timed(got, total, code, rss, note)


def _kill(proc) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


#: the 3 laws ``compare`` runs, by dynamics (pairwise and extension are single-integrator laws)
LAWS = {"single": "paper,pairwise,extension", "double": "paper,boundary-tanh,adaptive"}


def _dynamics(spec: Path) -> str:
    m = re.search(r'^dynamics\s*=\s*"(\w+)"', spec.read_text(encoding="utf-8"), re.M)
    return m.group(1) if m else "single"


def measure(name: str, spec: Path, out: Path, timeout: float,
            commands=("derive", "simulate", "check", "compare"),
            compare_budget: float | None = None) -> dict[str, Timed]:
    """Each of ``commands`` on ``spec`` (``compare_budget``: its --budget, default its
    own)."""
    res = {}
    if "derive" in commands:
        res["derive"] = _run(["derive", str(spec)], r"^potential \(r = ", timeout)
    if "simulate" in commands:
        res["simulate"] = _run(["simulate", str(spec), "--out", str(out / "sim"), "--t-end", "1",
                            "--force"], r"^\s*(spec|name|\|)", timeout)
    if "check" in commands:
        res["check"] = _run(["check", str(spec)], rf"^\[{name}\] ", timeout, stop_after_first=True)
    if "compare" in commands:
        extra = [] if compare_budget is None else ["--budget", f"{compare_budget:g}"]
        res["compare"] = _run(["compare", str(spec), "--laws", LAWS[_dynamics(spec)],
                               "--out", str(out / "cmp"), "--t-end", "1", "--force", *extra],
                              "exit", timeout)
    return res


def _fmt(t: Timed) -> str:
    if t.seconds is None:
        return f"> {t.total:.0f} ({t.note})"
    return f"{t.seconds:.1f}" + ("" if t.code in (0, 1) else f" (exit {t.code})")


def _worst(rows: list[Row], col: str) -> tuple[float, str]:
    vals = [(r.results[col].seconds if r.results[col].seconds is not None else float("inf"), r.name)
            for r in rows]
    return max(vals)


def _bytecode_state() -> str:
    """Whether SymPy's bytecode is on disk for this interpreter (``make`` writes it at
    install time).  Without it, and with PYTHONDONTWRITEBYTECODE set, each command
    compiles SymPy from source first: about 2 s more on every first result."""
    import importlib.util
    spec = importlib.util.find_spec("sympy")
    cached = spec is not None and spec.cached is not None and Path(spec.cached).exists()
    return "SymPy bytecode " + ("installed" if cached else "**not** installed (every command compiles it)")


def _dense_row(dense: Timed, trend: str) -> str:
    """The dense m = 24 row of the worst-case table, ``trend`` in its last column."""
    v = math.inf if dense.seconds is None else dense.seconds
    return (f"| dense m = 24 `derive`, checks included | {_fmt(dense)} s | dense24 | "
            f"<= {TARGETS['dense24']:g} s | {'yes' if v <= TARGETS['dense24'] else '**no**'} "
            f"| {trend} |")


def markdown(rows: list[Row], wall: float, previous: dict[str, str], dense: Timed | None = None) -> str:
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [SECTION, "",
             f"Written by `python -m bench.latency` on {now} ({len(rows)} specs, {wall:.0f} s; "
             f"load average {load:.2f} at the end; {_bytecode_state()}).  Seconds to each command's first result "
             "(module docstring), peak RSS of the largest command; specs in "
             "`bench/latency_specs/`.", "",
             "| worst case | value | spec | target | met | previous run |", "|---|---|---|---|---|---|"]
    for col in ("derive", "simulate", "check", "compare"):
        v, who = _worst(rows, col)
        tgt = TARGETS.get(col)
        met = "" if tgt is None else ("yes" if v <= tgt else "**no**")
        lines.append(f"| `{col}` first result | {v:.1f} s | {who} | "
                     f"{'' if tgt is None else f'<= {tgt:g} s'} | {met} | {previous.get(col, '')} |")
    rss = max((max(t.rss_mb for t in r.results.values()), r.name) for r in rows)
    if dense is not None:
        rss = max(rss, (dense.rss_mb, "dense24"))
    lines.append(f"| peak RSS, any command | {rss[0]:.0f} MB | {rss[1]} | <= {TARGETS['rss_mb']:g} MB | "
                 f"{'yes' if rss[0] <= TARGETS['rss_mb'] else '**no**'} | {previous.get('rss', '')} |")
    done = max((r.results["derive"].total, r.name) for r in rows)
    lines.append(f"| `derive` with its checks done | {done[0]:.1f} s | {done[1]} | | | |")
    if dense is not None:
        lines.append(_dense_row(dense, previous.get("dense24", "")))
    lines += ["", "| spec | dynamics | N | m | atoms | derive s | derive, checks done s | simulate s "
                  "| check s | compare s | peak RSS MB |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r.name} | {r.dynamics} | {r.N} | {r.m} | {r.atoms} | "
                     + _fmt(r.results["derive"]) + f" | {r.results['derive'].total:.1f} | "
                     + " | ".join(_fmt(r.results[c]) for c in ("simulate", "check", "compare"))
                     + f" | {max(t.rss_mb for t in r.results.values()):.0f} |")
    return "\n".join(lines) + "\n"


def previous_worst(text: str) -> dict[str, str]:
    """The worst cases of the last written section (for the trend column)."""
    out = {}
    if SECTION not in text:
        return out
    sec = text.split(SECTION, 1)[1].split("\n## ", 1)[0]
    for col in ("derive", "simulate", "check", "compare"):
        m = re.search(rf"\| `{col}` first result \| ([^|]+) \|", sec)
        if m:
            out[col] = m.group(1).strip()
    m = re.search(r"\| dense m = 24 `derive`, checks included \| ([^|]+) \|", sec)
    if m:
        out["dense24"] = m.group(1).strip()
    m = re.search(r"\| peak RSS, any command \| ([^|]+) \|", sec)
    if m:
        out["rss"] = m.group(1).strip()
    return out


def write_section(section: str) -> None:
    text = RESULTS.read_text(encoding="utf-8") if RESULTS.exists() else "# Benchmark results\n"
    if SECTION in text:
        head, rest = text.split(SECTION, 1)
        tail = rest.split("\n## ", 1)
        text = head + section + ("\n## " + tail[1] if len(tail) > 1 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    RESULTS.write_text(text, encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--specs", type=int, default=30, help="corpus size (default 30)")
    ap.add_argument("--quick", action="store_true", help="the first 4 specs only")
    ap.add_argument("--timeout", type=float, default=300.0,
                    help="seconds after which a command is stopped (default 300)")
    ap.add_argument("--no-write", action="store_true", help="print, do not write results.md")
    ap.add_argument("--dense-only", action="store_true",
                    help="measure only the dense m = 24 derive and replace that row of the "
                         "written section (saying when it was measured)")
    args = ap.parse_args(argv)
    if args.dense_only:
        return _dense_only(args)
    n = 4 if args.quick else args.specs
    if n < 1:
        ap.error("--specs: must be >= 1")
    SPECS_DIR.mkdir(exist_ok=True)
    rows = []
    start = time.monotonic()
    print(f"bench.latency: drawing {n} specs ...", file=sys.stderr, flush=True)
    for name, text, (dyn, N, m, atoms) in corpus(n):
        spec = SPECS_DIR / f"{name}.toml"
        spec.write_text(text, encoding="utf-8")
        with tempfile.TemporaryDirectory(prefix=f"tvswarm-lat-{name}-") as tmp:
            row = Row(name, dyn, N, m, atoms, measure(name, spec, Path(tmp), args.timeout))
        rows.append(row)
        print(f"bench.latency: {name} ({dyn}, N = {N}, m = {m}, {atoms}): "
              + ", ".join(f"{c} {_fmt(t)}" for c, t in row.results.items())
              + f", peak {max(t.rss_mb for t in row.results.values()):.0f} MB",
              file=sys.stderr, flush=True)
    dense = dense_derive(args.timeout)
    print(f"bench.latency: dense m = 24 derive, checks included: {_fmt(dense)}, "
          f"peak {dense.rss_mb:.0f} MB", file=sys.stderr, flush=True)
    prev = previous_worst(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    section = markdown(rows, time.monotonic() - start, prev, dense)
    if args.no_write:
        print(section)
    else:
        write_section(section)
        print(f"bench.latency: wrote the '{SECTION[3:]}' section of {RESULTS}", file=sys.stderr)
    return 0


def _dense_only(args) -> int:
    """``--dense-only``: the dense row again, written into the existing section."""
    dense = dense_derive(args.timeout)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    alone = f"re-measured alone {now}, load average {load:.2f}"
    print(f"bench.latency: dense m = 24 derive, checks included: {_fmt(dense)}, "
          f"peak {dense.rss_mb:.0f} MB", file=sys.stderr, flush=True)
    text = RESULTS.read_text(encoding="utf-8") if RESULTS.exists() else ""
    if args.no_write or SECTION not in text:
        print(_dense_row(dense, alone))
        return 0
    head, sec = text.split(SECTION, 1)
    body, sep, rest = sec.partition("\n## ")
    was = previous_worst(SECTION + body).get("dense24")    # the corpus run's value
    row = _dense_row(dense, f"{was} in the corpus run; {alone}" if was else alone)
    body = re.sub(r"(?m)^\| dense m = 24 `derive`, checks included \|.*$", row.replace("\\", "\\\\"), body)
    RESULTS.write_text(head + SECTION + body + sep + rest, encoding="utf-8")
    print(f"bench.latency: replaced the dense row of {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
