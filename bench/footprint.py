"""Footprint benchmark (issue 13 item 4): .text/.data/.bss and the worst stack per
function of the generated controller of both shipped examples and both backends, on the
host and a Cortex-M4F (arm-none-eabi-gcc), from codegen.footprint (the same table as
``tvswarm codegen --report``).  Sizes and stack are absolute figures of this toolchain,
not timings; the aim is the one of the issue: nothing beyond libm on the Cortex-M4F.

    python -m bench.footprint
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from codegen.emit import generate
from codegen.footprint import footprints, render, to_json
from symbolic.derive import derive
from symbolic.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("paper_single", "paper_double")
BACKENDS = ("sympy", "casadi")


def run(quick: bool = False) -> list[dict]:
    """One entry per (example, backend); ``quick`` changes nothing (it is all fast)."""
    out = []
    with tempfile.TemporaryDirectory(prefix="tvswarm-bench-footprint-") as tmp:
        for ex in EXAMPLES:
            der = derive(load_spec(ROOT / "examples" / f"{ex}.toml"))
            for backend in BACKENDS:
                gen = Path(tmp) / ex / backend
                generate(der, gen, backend=backend)
                fps = footprints(gen / f"{ex}.c")
                out.append({"example": ex, "backend": backend, "targets": to_json(fps),
                            "table": render(f"{ex} ({backend} backend)", fps)})
    return out


def table(res: list[dict]) -> str:
    return "\n\n".join(r["table"] for r in res)


def _target(r: dict, name: str) -> dict:
    return next(t for t in r["targets"] if t["target"] == name)


def verdicts(res: list[dict]) -> list[str]:
    out = []
    for r in res:
        m4 = _target(r, "cortex-m4f")
        what = f"{r['example']} ({r['backend']}) on the Cortex-M4F"
        if not m4["built"]:
            out.append(f"MISSED: {what}: {m4['unavailable']}")
        elif m4["beyond_libm"]:
            out.append(f"MISSED: {what} needs more than libm: {', '.join(m4['beyond_libm'])}")
        else:
            out.append(f"met: {what} needs nothing beyond libm")
    return out


def _stack(t: dict, fn: str) -> str:
    s = next((s for s in t["stack"] if s["function"] == fn), None)
    if s is None:
        return "-"
    return "unbounded" if s["unbounded"] else str(s["worst"] if s["worst"] is not None else s["own"])


def rows(res: list[dict]) -> list[tuple]:
    """Rows of bench.run_all's one table."""
    out = []
    for r in res:
        cells, met = [], None
        for t in r["targets"]:
            if not t["built"]:
                cells.append(f"{t['target']} not built")
                met = False
                continue
            o = t["object"]
            cells.append(f"{t['target']} {o['text']}/{o['data']}/{o['bss']} B, "
                         f"{_stack(t, r['example'] + '_control')} B")
            if t["target"] == "cortex-m4f":
                met = not t["beyond_libm"]
        out.append(("footprint", f"{r['example']} ({r['backend']}): .text/.data/.bss, worst "
                    f"stack of {r['example']}_control", "; ".join(cells),
                    "Cortex-M4F: nothing beyond libm", met))
    return out


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    res = run()
    print(table(res))
    print("\n".join(verdicts(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
