"""Findings: a property that fails on a run is a finding.  :data:`FINDINGS` lists them,
each with the shrunk case (a spec) and a command that reproduces it; ``python -m
verify.testing.properties KEY`` re-runs one (:func:`reproduce_finding`).

The catalogue is data: ``findings/index.toml`` holds one ``[[finding]]`` table per
finding (in order: key, property, theorem, case, shows, reproduce), ``case`` naming a
spec file in the same folder that runs as is with ``tvswarm simulate``.
"""

from __future__ import annotations

import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .closed_loop import run_case
from .results import PropertyResult
from .suite import check_run
from .tracking import center_tracks_optimum_as_h_to_0

FINDINGS_DIR = Path(__file__).resolve().parent / "findings"
_FIELDS = ("key", "property", "theorem", "case", "shows", "reproduce")


@dataclass(frozen=True)
class Finding:
    key: str
    property: str
    theorem: str
    case: str            # spec text (runs as is with `tvswarm simulate`)
    shows: str
    reproduce: str

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def load_findings(folder: Path = FINDINGS_DIR) -> list[Finding]:
    """The findings of ``folder/index.toml``, each case read from its spec file."""
    index = folder / "index.toml"
    with index.open("rb") as fh:
        doc = tomllib.load(fh)
    out = []
    for k, entry in enumerate(doc.get("finding", [])):
        missing = [f for f in _FIELDS if not isinstance(entry.get(f), str)]
        extra = sorted(set(entry) - set(_FIELDS))
        if missing or extra:
            raise ValueError(f"{index}: finding {k + 1}: "
                             + (f"missing text fields {missing}" if missing else "")
                             + ("; " if missing and extra else "")
                             + (f"unknown fields {extra}" if extra else ""))
        case = (folder / entry["case"]).read_text()
        out.append(Finding(entry["key"], entry["property"], entry["theorem"], case,
                           entry["shows"], entry["reproduce"]))
    keys = [f.key for f in out]
    if len(set(keys)) != len(keys):
        raise ValueError(f"{index}: duplicate finding keys {keys}")
    return out


FINDINGS: list[Finding] = load_findings()

FINDINGS_BY_KEY: dict[str, Finding] = {f.key: f for f in FINDINGS}


def reproduce_finding(key: str, out=None, spec_out: str | None = None
                      ) -> list[PropertyResult]:
    """ClosedLoopRun a finding's case and print every property (and the limit property of the
    centre for single-integrator cases in the class); ``spec_out`` writes the spec."""
    out = out or sys.stdout
    f = next((f for f in FINDINGS if f.key == key), None)
    if f is None:
        raise KeyError(f"no finding {key!r}; known: {', '.join(x.key for x in FINDINGS)}")
    if spec_out:
        Path(spec_out).write_text(f.case)
        print(f"wrote {spec_out}", file=out)
    run = run_case(f.case)
    results = check_run(run)
    if run.dynamics == "single" and run.in_class:
        results.append(center_tracks_optimum_as_h_to_0(f.case))
    print(f"{f.key}: {f.property} ({f.theorem})\n{f.shows}\n", file=out)
    print(f"  run: {run.trajectory.message}; step ratio {run.step_ratio:.3g}", file=out)
    for r in results:
        print("  " + r.to_text(), file=out)
    return results
