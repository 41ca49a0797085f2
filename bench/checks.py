"""Assumption-check benchmark (issue 14 item 4) and first-result latency (issue 15 goal 5):
time to the first printed result of every command on a 2-D non-quadratic cost with 6 agents
(log-cosh + 0.25‖x‖², single integrator), with a cold cache, a warm one and ``--no-checks``,
measured side by side in one run.  "First result" is the first line that is a result, not
a banner or a progress line:

* ``derive``: the first line on stdout (the whole text is printed at once);
* ``simulate --out``: the "run completed" (or "run stopped") line on stderr, the C run's
  outcome; also "metrics table", the summary table on stdout (status, errors, distances,
  β needed), which is printed before the PNG plots are drawn; and the wall time of the
  command (generating, compiling, metrics, plots).  "cost edited": once more with the
  warm cache after a change of the cost (:data:`EDIT`), the edit-and-rerun loop;
* ``check``: the one-line assumption verdicts on stderr ("[NAME] assumptions: … hold, …
  FAIL …; Theorem … applies"), printed before the proof steps run; with ``--no-checks``
  there are no verdicts, and the first proof-step progress line ("check [1]") stands in
  (it shows that the derivation is done and the steps start).  Without ``--quick`` also
  the wall time of the whole check (proof steps, simulation, gain certificate);
* in-process: ``check_assumptions`` with no cache, with the disk cache (a new process's
  first call) and with the in-process cache, and the ratios.

Each command runs as ``python -m verify.cli`` in a child process with ``TVSWARM_CACHE`` set
to a fresh folder ("cold": no assumption verdicts, no compiled objects) or to the folder
a previous run of the same command filled ("warm").

    python -m bench.checks [--quick] [--base DIR] [--write]

``--write``: put the table into bench/results.md as the section "## Assumption checks"
(replacing it; ``python -m bench.run_all`` rewrites results.md with it in the one table).

``--base DIR``: also time every command from another source tree (e.g. the commit before
the change, ``git archive REV | tar -x -C DIR``), each run right before the same run of
this tree (so both see the same load), as the "before" rows and the ratios.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AIM_S = 5.0

SPEC = """name = "logcosh6"
dynamics = "single"
agents = 6
state = ["rx", "ry"]
cost = "log(cosh(rx - i*sin(0.2*t))) + log(cosh(ry)) + 0.25*(rx**2 + ry**2)"

[gains]
alpha = 2.0
beta = 5.0
tau = 1.0

[swarm]
radius = 5.0
spacing = 0.5

[simulation]
t_end = 10.0
dt = 1.0e-3
"""

#: simulate once more with the warm cache after this edit of the cost ("cost edited")
EDIT = ("0.25*(rx**2 + ry**2)", "0.3*(rx**2 + ry**2)")

#: command -> (extra arguments, regex on a merged output line that is "the first result",
#: {name: regex of a later result also timed}); None: the first line on stdout
COMMANDS = {
    "derive": ([], None, {}),
    "simulate": (["--out", "{tmp}/sim-{tag}", "--force"], r"\] run (completed|stopped)",
                 {"metrics table": r"^spec\s+status\s"}),
    "check": (["--report-only"], r"\] assumptions: |^\s+check \[1\]", {}),
}


def timed(argv, env, marker, stop_at_marker=False, src=ROOT, timeout=1800, extra=None):
    """(seconds to the first-result line, wall seconds or None, exit code, {name: seconds
    to the line of ``extra[name]``})."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "verify.cli", *argv], cwd=src, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = [None]
    later = {}
    hit = threading.Event()

    def watch(stream, is_stdout):
        for line in stream:
            now = time.perf_counter() - start
            if first[0] is None and ((marker is None and is_stdout) or
                                     (marker is not None and re.search(marker, line))):
                first[0] = now
                hit.set()
            for name, rx in (extra or {}).items():
                if name not in later and re.search(rx, line):
                    later[name] = now
    threads = [threading.Thread(target=watch, args=(proc.stdout, True), daemon=True),
               threading.Thread(target=watch, args=(proc.stderr, False), daemon=True)]
    for t in threads:
        t.start()
    if stop_at_marker:
        hit.wait(timeout)
        proc.terminate()          # the child we started, by its own handle
        proc.wait()
        return first[0], None, proc.returncode, later
    code = proc.wait(timeout)
    for t in threads:
        t.join(5)
    return first[0], time.perf_counter() - start, code, later


def _env(cache: Path | str, src: Path = ROOT) -> dict:
    env = dict(os.environ, TVSWARM_CACHE=str(cache), PYTHONPATH=str(src))
    env.pop("CI", None)
    return env


def in_process() -> dict:
    """check_assumptions: no cache / disk cache / in-process cache, in this process."""
    from symbolic import check_cache
    from symbolic.assumptions import check_assumptions
    from symbolic.derive import derive
    from symbolic.spec import parse_spec
    der = derive(parse_spec(SPEC))
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        old = os.environ.get("TVSWARM_CACHE")
        os.environ["TVSWARM_CACHE"] = cache
        try:
            check_cache.clear_memory()
            t = time.perf_counter()
            check_assumptions(der, cache=False)
            out["uncached_s"] = time.perf_counter() - t
            check_cache.clear_memory()
            check_assumptions(der)                      # fills the disk cache
            check_cache.clear_memory()
            t = time.perf_counter()
            check_assumptions(der)
            out["disk_hit_s"] = time.perf_counter() - t
            t = time.perf_counter()
            check_assumptions(der)
            out["memory_hit_s"] = time.perf_counter() - t
        finally:
            check_cache.clear_memory()
            if old is None:
                os.environ.pop("TVSWARM_CACHE", None)
            else:
                os.environ["TVSWARM_CACHE"] = old
    return out


def run(quick: bool, base: str | None = None) -> dict:
    trees = [("this", ROOT)] + ([("base", Path(base).resolve())] if base else [])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "logcosh6.toml"
        spec.write_text(SPEC)
        for name, (extra, marker, later) in COMMANDS.items():
            row = {"command": name}
            for tag, flags in (("cold", []), ("warm", []), ("no_checks", ["--no-checks"])):
                for tree, src in reversed(trees):      # the base run first, then this tree
                    key = tag if tree == "this" else f"base_{tag}"
                    cache = Path(tmp) / f"{tree}-{name}-{tag}"
                    if tag == "warm":     # fill the cache first (untimed)
                        timed([name, str(spec), *[a.format(tmp=tmp, tag=f"{tree}-fill")
                                                  for a in extra]],
                              _env(cache, src), marker, stop_at_marker=name == "check", src=src)
                    argv = [name, str(spec), *[a.format(tmp=tmp, tag=f"{tree}-{tag}")
                                               for a in extra], *flags]
                    stop = name == "check" and (quick or tag != "warm")
                    first, wall, code, more = timed(argv, _env(cache, src), marker,
                                                    stop_at_marker=stop, src=src, extra=later)
                    row[key] = {"first_s": first, "wall_s": wall, "exit": code, "later": more}
                    if tag == "warm" and name == "simulate":   # the cost edited, rerun
                        edited = Path(tmp) / "logcosh6_edited.toml"
                        edited.write_text(SPEC.replace(*EDIT))
                        argv = [name, str(edited),
                                *[a.format(tmp=tmp, tag=f"{tree}-edited") for a in extra]]
                        first, wall, code, more = timed(argv, _env(cache, src), marker,
                                                        src=src, extra=later)
                        row[key.replace("warm", "edited")] = {
                            "first_s": first, "wall_s": wall, "exit": code, "later": more}
            rows.append(row)
    return {"commands": rows, "in_process": in_process(), "quick": quick, "base": base,
            "load": os.getloadavg()[0]}


def _s(v) -> str:
    return "—" if v is None else f"{v:.2f} s"


def _x(a, b) -> str:
    return "—" if a is None or b is None or b <= 0 else f"{a / b:.1f}x"


def table(res: dict) -> str:
    lines = ["| command | first result, cold cache | warm cache | --no-checks | cold / warm | "
             "wall: cold / warm / --no-checks |", "|---|---|---|---|---|---|"]
    for r in res["commands"]:
        names = [""] + sorted({k for t in ("cold", "warm", "no_checks")
                               for k in r[t].get("later", {})})
        for pre, label in (("", ""), ("base_", " (before the change, --base)")):
            if pre and f"{pre}cold" not in r:
                continue
            c, w, n = r[f"{pre}cold"], r[f"{pre}warm"], r[f"{pre}no_checks"]
            for extra in names:
                f = ((lambda d: d["first_s"]) if not extra else
                     (lambda d, e=extra: d.get("later", {}).get(e)))
                lines.append(f"| {r['command']}{': ' + extra if extra else ''}{label} | "
                             f"{_s(f(c))} | {_s(f(w))} | {_s(f(n))} | {_x(f(c), f(w))} | "
                             + (f"{_s(c['wall_s'])} / {_s(w['wall_s'])} / {_s(n['wall_s'])} |"
                                if not extra else " |"))
        for pre, label in (("", ""), ("base_", " (before the change, --base)")):
            e = r.get(f"{pre}edited")
            if e is not None:
                lines.append(f"| {r['command']}: cost edited, warm cache{label} | | "
                             f"{_s(e['first_s'])} (metrics table "
                             f"{_s(e['later'].get('metrics table'))}) | | | {_s(e['wall_s'])} |")
        if "base_cold" in r:
            lines.append(f"| {r['command']}: before / this, first result | "
                         + " | ".join(_x(r[f"base_{t}"]["first_s"], r[t]["first_s"])
                                      for t in ("cold", "warm", "no_checks")) + " | | |")
    p = res["in_process"]
    lines += ["", "| check_assumptions (6 agents, 6 distinct Hessians) | seconds | "
              "uncached / this |", "|---|---|---|",
              f"| no cache | {p['uncached_s']:.3f} | 1x |",
              f"| disk cache hit (new process) | {p['disk_hit_s']:.3f} | "
              f"{_x(p['uncached_s'], p['disk_hit_s'])} |",
              f"| in-process hit | {p['memory_hit_s']:.5f} | "
              f"{_x(p['uncached_s'], p['memory_hit_s'])} |",
              "", f"load average (1 min) after: {res['load']:.2f} (shared machine)"]
    return "\n".join(lines)


def verdicts(res: dict) -> list[str]:
    out = []
    for r in res["commands"]:
        for tag in ("cold", "warm", "no_checks", "edited"):
            if tag not in r:
                continue
            f = r[tag]["first_s"]
            what = f"{r['command']} ({tag.replace('_', '-')})"
            if f is None:
                out.append(f"MISSED ({what}): no first result (exit {r[tag]['exit']})")
            elif f > AIM_S:
                out.append(f"MISSED ({what}): first result after {f:.1f} s (> {AIM_S:g} s)")
            else:
                out.append(f"met ({what}): first result after {f:.1f} s (<= {AIM_S:g} s)")
        for name in COMMANDS[r["command"]][2]:
            out.append(f"{r['command']}, {name} (not the aim, for the reader): " + ", ".join(
                f"{_s(r[t]['later'].get(name))} {t.replace('_', '-')}"
                for t in ("cold", "warm", "no_checks")))
    return out


def rows(res: dict) -> list[tuple]:
    """Rows for bench.run_all's one table."""
    out = []
    for r in res["commands"]:
        c, w = r["cold"]["first_s"], r["warm"]["first_s"]
        for tag, v in (("cold cache", c), ("warm cache", w),
                       ("--no-checks", r["no_checks"]["first_s"])):
            out.append(("checks", f"logcosh6: {r['command']}, first result, {tag} "
                        f"(cold / warm {_x(c, w)})" if tag == "cold cache" else
                        f"logcosh6: {r['command']}, first result, {tag}",
                        _s(v), f"<= {AIM_S:g} s on this machine",
                        v is not None and v <= AIM_S))
        for name in COMMANDS[r["command"]][2]:
            for tag, t in (("cold cache", "cold"), ("warm cache", "warm"),
                           ("--no-checks", "no_checks")):
                out.append(("checks", f"logcosh6: {r['command']}, {name}, {tag}",
                            _s(r[t]["later"].get(name)), "", None))
    p = res["in_process"]
    out.append(("checks", f"check_assumptions: uncached / disk hit ({p['uncached_s']:.2f} s / "
                f"{p['disk_hit_s']:.3f} s)", _x(p["uncached_s"], p["disk_hit_s"]), "", None))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="check: first result only")
    ap.add_argument("--base", default=None, metavar="DIR",
                    help="also time every command from this source tree (the 'before' rows)")
    ap.add_argument("--write", action="store_true", help="write the section of results.md")
    args = ap.parse_args(argv)
    res = run(args.quick, args.base)
    md = table(res) + "\n\n" + "\n".join(f"- {v}" for v in verdicts(res))
    print(md)
    if args.write:
        write_section(md, args.quick)
    return 0


SECTION = "## Assumption checks"


def write_section(md: str, quick: bool) -> None:
    from datetime import datetime, timezone
    path = ROOT / "bench" / "results.md"
    text = path.read_text() if path.exists() else "# Benchmark results\n"
    body = (f"{SECTION}\n\n`python -m bench.checks{' --quick' if quick else ''}` on "
            f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC: the spec of bench.checks.SPEC "
            "(log(cosh(rx - i sin(0.2 t))) + log(cosh(ry)) + 0.25‖x‖², 6 agents, single "
            "integrator), every command in its own process; cold = empty cache (assumption "
            "verdicts, compiled objects), warm = the cache a previous run filled.\n\n" + md + "\n")
    k = text.find("\n" + SECTION)
    if k >= 0:
        end = text.find("\n## ", k + 1)
        text = text[:k + 1] + body + ("" if end < 0 else "\n" + text[end + 1:])
    else:
        s = text.find("\n## Sweep")
        text = (text.rstrip() + "\n\n" + body) if s < 0 else \
            (text[:s + 1] + body + "\n" + text[s + 1:])
    path.write_text(text)


if __name__ == "__main__":
    raise SystemExit(main())
