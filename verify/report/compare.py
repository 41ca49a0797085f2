"""``tvswarm compare``: the same spec and start under several control laws
(symbolic.law), side by side: ``compare.json``, ``compare.md`` and figures.

Every law runs from the spec's own initial state and settings (Euler; the law's
state from NAME_state_init).  The JSON is
``{"spec": NAME, "laws": {LAW: {"status", "metrics", "target", "proof", "uses"}},
"recommendation": {"law", "line"}}``; ``target`` is the law's own target (the centre, or
the weighted centre for a weighted law: :func:`symbolic.law.target`) with its measured
tail max and its conclusion's status; ``recommendation`` is :func:`recommend`; ``proof`` is the
summary of ``tvswarm check`` for that law's own proof (issue 12, "Proofs per law":
:func:`verify.theory.proofs.engine.check_proofs` re-derives the steps for the law's
closed loop), run on the same simulated run (its sampled gain values; no second
simulation, no interval certificate): ``{"proved": n, "checked": n, "refuted": n,
"numerical": n, "assumed": n, "not_applicable": n, "open": [ids of steps "not
established"], "budget": [ids of those the budget cut short], "refuted_steps": [ids],
"conclusions": {name: status}, "needs": {block: obligation}}``.  With ``proofs=False``
(``--no-proof``) it is ``{"status": "not checked (--no-proof)", "needs": ...}``.
The proofs run beside the simulations, within the command's budget, and are cached by
law and spec (:mod:`verify.report.law_proofs`).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from symbolic import guard
from symbolic.law import LawError, information, law_from_names, target
from symbolic.spec import Problem, SpecError, dump_spec, parse_spec
from verify.report.plots import pyplot
from verify.sim.pipeline import RunResult, run_spec

from .law_proofs import ProofRunner, proof_status

#: the scalar metrics compared (when present)
KEYS = ("center_error_tail_max", "weighted_center_error_tail_max", "velocity_error_tail_max",
        "min_distance", "edges_lost", "formation_error_tail_max", "sign_switches_per_second",
        "beta_max", "gain_ratio_max")


def law_problem(problem: Problem, names: str, epsilon: float | None = None) -> Problem:
    """``problem`` under the law named ``names`` (blocks joined by ``+``; ``epsilon``: the
    boundary-layer width, else the spec's), validated as a spec would be (SpecError
    naming ``--laws``)."""
    eps = problem.law.epsilon if epsilon is None else epsilon
    try:
        law = law_from_names(names, problem.dynamics, eps, problem.law.gamma)
    except LawError as exc:
        raise SpecError("--laws", f"{names!r}: {str(exc).split(': ', 1)[1]}") from None
    return parse_spec(dump_spec(replace(problem, law=law)))


def smoothed(problem: Problem, names: str) -> bool:
    """Whether the law ``names`` has a boundary-layer (smoothing) block."""
    return law_problem(problem, names).law.smoothing is not None


def expand_epsilons(problem: Problem, laws: list[str],
                    epsilons: list[float] | None) -> dict[str, Problem]:
    """The runs of ``tvswarm compare``: each law once, and each law with a boundary block
    once per ε of ``epsilons`` (named ``LAW@eps=E``)."""
    out: dict[str, Problem] = {}
    for name in laws:
        p = law_problem(problem, name)
        if epsilons and p.law.smoothing:
            for e in epsilons:
                out[f"{name}@eps={e:.12g}"] = law_problem(problem, name, e)
        else:
            out[name] = p
    return out


def compare_laws(problem: Problem, laws: list[str], out: Path, *, backend: str = "sympy",
                 log=print, proofs: bool = True, runs: dict | None = None,
                 proof_entries: dict | None = None, skipped: str = "--no-proof",
                 epsilons: list[float] | None = None) -> dict:
    """Run ``problem`` under each law; write ``out/compare.json``, ``out/compare.md`` and
    ``out/compare_*.png``; return the JSON object.  ``runs`` / ``proof_entries`` (by law
    name): runs and proof summaries already made (``tvswarm paper`` reuses its Example 1
    run and check for the printed law); ``skipped`` names why proofs are not checked.
    ``epsilons``: every law with a boundary block runs once per ε (``LAW@eps=E``) and
    compare.md gets the tracking error against ε (:mod:`verify.report.compare_eps`)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs, proof_entries = dict(runs or {}), dict(proof_entries or {})
    problems = expand_epsilons(problem, laws, epsilons)             # all errors first
    results: dict[str, RunResult] = {}
    todo = [n for n in problems if proofs and n not in proof_entries]
    with ProofRunner(log, total=len(todo)) as prover:
        for name, p in problems.items():
            d = name.replace("+", "_").replace("@eps=", "_eps")
            with guard.exempt():          # the runs are the main output: no budget stops them
                results[name] = runs.get(name) or run_spec(p, out / d, backend=backend,
                                                           label=f"{problem.name}:{name}", log=log)
            if proofs and name not in proof_entries:
                prover.submit(name, results[name])    # proved while the next law simulates
        doc = {"spec": problem.name, "laws": {}}
        for name, r in results.items():
            m = r.metrics.to_dict()
            proof = proof_entries.get(name) or (prover.result(name) if proofs
                                                else proof_status(r.problem.law, skipped))
            doc["laws"][name] = {"status": r.trajectory.status,
                                 "metrics": {k: m[k] for k in KEYS if k in m},
                                 "target": _target(r, m, proof), "proof": proof,
                                 "uses": information(r.problem.law)}
    doc["recommendation"] = recommend(doc)
    (out / "compare.json").write_text(json.dumps(doc, indent=1))
    figs = _figures(results, out)
    if epsilons:
        from .compare_eps import eps_figure
        figs.update(eps_figure(problem, results, out))
    (out / "compare.md").write_text(_markdown(problem, doc, figs))
    doc["figures"] = figs
    return doc


#: the conclusion statuses under which a law's proof covers the spec, best first
COVERED = ("holds", "holds if corrected")


def _target(r: RunResult, m: dict, proof: dict) -> dict:
    """compare.json's ``target`` of one law: its own target metric, measured, and the
    status of the conclusion its proof draws about it ("not checked" without a proof)."""
    t = target(r.problem.law, r.problem.dynamics)
    return {"name": t.name, "metric": t.metric, "value": m.get(t.metric),
            "conclusion": proof.get("conclusions", {}).get(t.conclusion, "not checked")}


def recommend(doc: dict) -> dict:
    """The law to use, from compare.json's entries: among the runs that finished with no
    collision and no lost initial edge, the laws whose own proof covers the spec (their
    target's conclusion holds, or holds once the paper's typos are corrected), the
    better status first, then the smaller target error.  When no law is covered, say so
    and name the best measured one.  ``{"law": NAME or None, "line": text}``."""
    safe = {n: e for n, e in doc["laws"].items()
            if e["status"] == "ok" and not e["metrics"].get("edges_lost")
            and e["target"]["value"] is not None and np.isfinite(e["target"]["value"])}
    covered = [n for n, e in safe.items() if e["target"]["conclusion"] in COVERED]
    err = lambda n: safe[n]["target"]["value"]
    if covered:
        best = min(covered, key=lambda n: (COVERED.index(safe[n]["target"]["conclusion"]),
                                           err(n)))
        t = safe[best]["target"]
        return {"law": best, "line": f"recommended: {best} (its conclusion: {t['conclusion']}; "
                                     f"{t['name']} error {t['value']:.3g}; no collisions)"}
    checked = any("conclusions" in e["proof"] for e in doc["laws"].values())
    why = ("no law in the catalogue covers the spec (no law's own conclusion holds for it)"
           if checked else "no proof was checked, so no law is known to cover the spec")
    if not safe:
        return {"law": None, "line": f"recommended: none — {why}, and every run collided, "
                                     f"lost an initial edge or failed"}
    best = min(safe, key=err)
    t = safe[best]["target"]
    return {"law": None, "line": f"recommended: none — {why}; best measured: {best} "
                                 f"({t['name']} error {t['value']:.3g}, no collisions)"}


def target_label(targets) -> str:
    """The y label of compare_center.png: the targets plotted (each law's own), e.g.
    "centre error" when no law is weighted, whatever the spec's Hessians."""
    names = sorted({t.name for t in targets})
    return f"{' / '.join(names)} error (each law's own target)"


def _figures(results: dict[str, RunResult], out: Path) -> dict[str, str]:
    plt = pyplot()
    figs = {}
    targets = {name: target(r.problem.law, r.problem.dynamics) for name, r in results.items()}

    def figure(key: str, fname: str, ylabel: str, lines) -> None:
        """One figure over t: ``lines`` of (label, values, log scale)."""
        fig, ax = plt.subplots(figsize=(7, 3.6))
        for label, t, y, log in lines:
            (ax.semilogy if log else ax.plot)(t, np.maximum(y, 1e-16) if log else y,
                                              label=label)
        ax.set_xlabel("t")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
        figs[key] = fname

    figure("center", "compare_center.png", target_label(targets.values()),
           [(f"{name} ({targets[name].name})", r.metrics.values["t"],      # each law's target
             r.metrics.values[targets[name].metric.removesuffix("_tail_max")], True)
            for name, r in results.items()])
    figure("distance", "compare_distance.png", "min distance",
           [(name, r.metrics.values["t"], r.trajectory.min_distance, False)
            for name, r in results.items()])
    est = [(name, r.metrics.values["t"], r.metrics.values["estimator_spread"], True)
           for name, r in results.items() if "estimator_spread" in r.metrics.values]
    if est:    # law estimator: how far the agents' estimates are apart, over time
        figure("estimator", "compare_estimator.png",
               "estimate spread max_q (max_i - min_i) yhat_iq", est)
    return figs


def compare_markdown(problem: Problem, doc: dict, *, level: int = 2, prefix: str = "",
                     title: str | None = None) -> str:
    """The comparison of :func:`compare_laws`'s ``doc`` as a section of another report."""
    return _markdown(problem, doc, doc.get("figures", {}), level=level, prefix=prefix,
                     title=title)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return "-" if v is None else str(v)


def _markdown(problem: Problem, doc: dict, figs: dict[str, str], *, level: int = 1,
              prefix: str = "", title: str | None = None) -> str:
    """compare.md (``level``/``prefix``/``title``: the same as a section of another
    report, figures under ``prefix``)."""
    keys = [k for k in KEYS if any(k in e["metrics"] for e in doc["laws"].values())]
    h = "#" * level
    lines = [f"{h} {title or f'Laws compared on `{problem.name}`'}", "",
             f"Same start, t_end = {problem.simulation.t_end:g}, dt = {problem.simulation.dt:g} "
             f"(Euler). Each law is measured first by its own target (the centre, or the "
             f"weighted centre for a weighted law) and the status its proof gives it.", "",
             "| law | status | target | target error (tail max) | its conclusion | "
             + " | ".join(keys) + " |",
             "|---|---|---|---|---|" + "---|" * len(keys)]
    for name, e in doc["laws"].items():
        t = e.get("target") or {}
        lines.append(f"| {name} | {e['status']} | {t.get('name', '-')} | "
                     f"{_fmt(t.get('value'))} | {t.get('conclusion', '-')} | " +
                     " | ".join(_fmt(e["metrics"].get(k)) for k in keys) + " |")
    if "recommendation" in doc:
        lines += ["", f"**{doc['recommendation']['line']}**"]
    if any("@eps=" in n for n in doc["laws"]):
        from .compare_eps import eps_markdown
        lines += ["", f"{h}# Tracking error against ε", "", eps_markdown(problem, doc)]
    lines += ["", f"{h}# What each law uses", ""]
    lines += [f"- **{name}**: {e['uses']}" for name, e in doc["laws"].items() if "uses" in e]
    lines += ["", f"{h}# Proofs", "", _proof_markdown(doc)]
    lines += ["", f"{h}# Figures", ""] + [f"![{k}]({prefix}{v})" for k, v in figs.items()]
    return "\n".join(lines) + "\n"


def _proof_markdown(doc: dict) -> str:
    """The per-law proof summary (``tvswarm check`` on each law's own closed loop)."""
    rows = []
    checked = [(n, e["proof"]) for n, e in doc["laws"].items() if "proved" in e["proof"]]
    if checked:
        rows += ["Each law's own proof, step by step (`tvswarm check` with the law's closed "
                 "loop; gain hypotheses from this run's samples, no certificate):", "",
                 "| law | proved | checked | refuted | numerical | open steps | refuted steps "
                 "| conclusions |", "|---|---|---|---|---|---|---|---|"]
        for name, p in checked:
            concl = "; ".join(f"{k}: **{v}**" for k, v in p["conclusions"].items())
            rows.append(f"| {name} | {p['proved']} | {p['checked']} | {p['refuted']} | "
                        f"{p['numerical']} | {', '.join(p['open']) or '-'} | "
                        f"{', '.join(p['refuted_steps']) or '-'} | {concl} |")
        rows.append("")
    rest = [(n, e["proof"]) for n, e in doc["laws"].items() if "proved" not in e["proof"]]
    for name, p in rest:
        rows.append(f"- **{name}**: {p['status']}")
    rows += ["", "What each block's proof needs:", ""]
    for name, e in doc["laws"].items():
        for block, need in e["proof"]["needs"].items():
            rows.append(f"- **{name}** / {block}: {need}")
    return "\n".join(rows)
