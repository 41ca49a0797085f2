"""`tvswarm paper`: both examples of Section V end to end, with a report."""

from __future__ import annotations

import json
from pathlib import Path

from symbolic.spec import load_spec
from verify.sim.pipeline import run_spec, stderr_log, with_overrides
from verify.report.plots import plot_result
from verify.report.markdown import findings_text, run_section, summary_table
from verify.report.compare import compare_laws, compare_markdown
from verify.report.law_proofs import proof_summary
from verify.theory.check_report import run_check
from verify.theory.gains import run_envelope

EXAMPLES = (
    ("paper_single.toml", "Example 1 — single integrator, Eq. (costfunc1), algorithm Eq. (usingleswarm)"),
    ("paper_double.toml", "Example 2 — double integrator, Eq. (costfunc3), algorithm Eq. (uswarm)"),
)


#: the repaired single-integrator laws compared with the printed one on Example 1
REPAIRED = ("pairwise", "extension", "pairwise+boundary-tanh")
LAWS_DIR = "laws_single"


def example_path(name: str) -> Path:
    """The shipped example spec (from the source tree)."""
    here = Path(__file__).resolve().parents[2] / "examples" / name
    if here.is_file():
        return here
    raise FileNotFoundError(f"example spec {name} not found (expected at {here})")


def run_paper(out: Path, quick: bool = False, force: bool = False) -> int:
    """Everything is written into a temporary sibling of ``out`` and swapped in at the
    end (codegen.atomic): an interrupted run leaves the previous report intact.  A
    non-empty ``out`` is only replaced with ``force``."""
    from codegen.atomic import atomic_output
    final = Path(out)
    with atomic_output(final, force=force) as out:
        results = _run_paper(out, quick)
    print(summary_table(results))
    findings = findings_text(results)
    if findings:
        print("\nwhere the runs disagree with the paper's claims:\n" + findings)
    print(f"\nreport: {final / 'report.md'}")
    return 0


def _run_paper(out: Path, quick: bool) -> list:
    out.mkdir(parents=True, exist_ok=True)
    results, sections = [], []
    for fname, title in EXAMPLES:
        problem = load_spec(example_path(fname))
        if quick:
            problem = with_overrides(problem, t_end=2.0, dt=1e-3)
        r = plot_result(run_spec(problem, out / problem.name, label=problem.name, log=stderr_log))
        results.append(r)
        tr = r.trajectory
        rep = run_check(r.problem, der=r.derivation, metrics=r.metrics.values,
                        x0=tr.x[0], simulate=False,
                        envelope=run_envelope(r.derivation, r.assumptions, tr.t, tr.x, tr.v))
        # report.md keeps one line per table row; the notes and the full data in files
        (out / problem.name / "check.txt").write_text(rep.to_text() + "\n")
        (out / problem.name / "check.json").write_text(json.dumps(rep.to_dict(), indent=1))
        sections.append(run_section(r, out, title, rep.to_markdown(
            full=(f"{problem.name}/check.txt", f"{problem.name}/check.json"))))
        if problem.dynamics == "single":
            sections.append(_laws_section(problem, r, rep, out, quick))
    head = ["# tvswarm: reproduction of Section V",
            "Both examples of Rahili, Ren & Ghapani, *Distributed Convex Optimization of "
            "Time-Varying Cost Functions with Swarm Tracking Behavior for Continuous-time "
            "Dynamics*, derived, generated as C, compiled and simulated by tvswarm. "
            "The paper's figures sgldisfig and dblswarmfig are missing from its source; the "
            "trajectory plots below are ours. Metrics are measurements of these runs, not "
            "claims: where they disagree with the paper, the report says so.",
            "```\n" + summary_table(results) + "\n```"]
    (out / "report.md").write_text("\n\n".join(head + sections) + "\n")
    return results


def _laws_section(problem, r, rep, out: Path, quick: bool) -> str:
    """Example 1 under the printed law (Eq. usingleswarm, this run and its check) and
    the repaired laws of issue 12 (:data:`REPAIRED`), from the same start
    (:func:`verify.report.compare.compare_laws`; their proofs are checked on their own
    runs without the interval certificate; ``quick`` skips those checks)."""
    doc = compare_laws(problem, ["paper", *REPAIRED], out / LAWS_DIR, log=stderr_log,
                       proofs=not quick, runs={"paper": r},
                       proof_entries={"paper": proof_summary(rep, problem.law)},
                       skipped="--quick")
    lead = ("The printed single-integrator law Eq. (usingleswarm) against the repaired laws "
            "(`[law]` blocks: `pairwise` sign terms, the dynamic `extension` running Eq. "
            "(uswarm) on an internal velocity, `pairwise` with a tanh boundary layer), same "
            "start and horizon as Example 1. Metrics are measurements of these runs; the "
            "proof columns are `tvswarm check` on each law's own closed loop (gain "
            "hypotheses from the run's samples; no interval certificate for the repaired "
            "laws)." + (" With `--quick` only the printed law's proof is checked." if quick
                        else ""))
    body = compare_markdown(problem, doc, level=2, prefix=f"{LAWS_DIR}/",
                            title="Example 1 under the printed and the repaired laws")
    head, rest = body.split("\n", 1)
    return head + "\n\n" + lead + "\n" + rest
