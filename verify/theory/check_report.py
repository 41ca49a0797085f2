"""`tvswarm check`: every proof step with two levels — its own verdict and the
conclusion's status for the spec — the final status of each conclusion of the theorem
with the chain behind it, and the gain report.

Verdicts (see :mod:`verify.theory.proofs.claims`): ``proved`` — a general argument (for a
spec: its own N, m, every agent); ``checked for N ≤ 4, m ≤ 2`` — bounded instances only;
``refuted`` — a concrete counterexample, confirmed exactly, with its reading;
``numerical`` — at least MIN_SAMPLES sampled points met the hypotheses, not proved;
``assumed`` — a hypothesis of the theorem; ``not applicable`` — the spec does not meet a
premise the step needs; ``not established`` — nothing conclusive (budget, failed solve,
too few samples).  Status propagation: :mod:`verify.theory.proofs.status`.

The gain hypotheses (``T1.H.gain``, ``T2.H.gain``) get their verdict from the run and the
certificate (:func:`gain_claim`), the same way for both theorems.
"""

from __future__ import annotations

import math
import tempfile
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from symbolic import guard
from symbolic.assumptions import AssumptionReport, check_assumptions
from symbolic.derive import Derivation, derive
from symbolic.spec import Problem
from verify.theory.gains import (Envelope, GainReport, Region, RunRegion, default_region,
                                 envelope_region, gain_report, run_envelope)


@dataclass(frozen=True)
class CheckReport:
    problem: Problem
    claims: tuple
    gains: GainReport | None
    assumptions: AssumptionReport
    notes: tuple = field(default=())

    @property
    def conclusions(self) -> tuple:
        from verify.theory.proofs.status import conclusions
        return conclusions(self.claims)

    def to_dict(self) -> dict:
        return {"spec": self.problem.name, "dynamics": self.problem.dynamics,
                "conclusions": [c.to_dict() for c in self.conclusions],
                "claims": [claim_dict(c) for c in self.claims],
                "gains": None if self.gains is None else self.gains.to_dict(),
                "assumptions": self.assumptions.to_dict(), "notes": list(self.notes)}

    def conclusions_text(self, verbose: bool = False) -> str:
        """The theorem conclusions; by default each chain is summarised (its size, the count
        per status and, per status other than "holds", at most CHAIN_LIMIT claim ids); ``verbose``:
        every claim of every chain."""
        lines = ["theorem conclusions (final status for this spec; chain = claims it rests on):"]
        thm = None
        for c in self.conclusions:
            if c.theorem != thm:
                thm = c.theorem
                lines.append(f" Theorem {thm}:")
            lines.append(c.to_text() if verbose else _conclusion_short(c))
        return "\n".join(lines)

    def to_text(self, verbose: bool = False) -> str:
        """The conclusions, one table line per claim (no line breaks inside a cell), then
        the numbered notes the rows point to (``[n]`` in the evidence column: the full
        claim, the evidence or counterexample, the reading), the corrections, the gain and
        assumption reports.  By default a note's text stops after NOTE_LIMIT characters
        (NOTE_LINES lines) and says so; ``verbose`` prints notes and chains in full."""
        notes: list[str] = []
        cut = [False]
        rows = [_row(c, notes, verbose, cut) for c in self.claims]
        head = ("theorem", "step", "verdict (step)", "status (spec)", "claim", "evidence")
        widths = [max(len(str(r[k])) for r in rows + [head]) for k in range(6)]
        fmt = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip()
        lines = [f"# tvswarm check: {self.problem.name} ({self.problem.dynamics} integrator)", "",
                 self.conclusions_text(verbose), "",
                 fmt(head), "  ".join("-" * w for w in widths)]
        lines += [fmt(r) for r in rows]
        if notes:
            lines += ["", "notes (referenced as [n] in the evidence column):"] + notes
        corrections = [c for c in self.claims if c.correction is not None]
        if corrections:
            lines += ["", "corrections found for refuted steps:"]
            for c in corrections:
                k = c.correction
                lines += _wrap(f"{c.step}: {k.change} -> step {k.verdict}; downstream: "
                               + ", ".join(f"{a} {b}" for a, b in k.downstream)
                               + ("" if k.complete else " (does not repair every dependent step)"),
                               "  ", "      ")
        lines += ["", "" if self.gains is None else self.gains.to_text(), "",
                  self.assumptions.to_text()]
        lines += [f"note: {n}" for n in self.notes]
        if not verbose and (cut[0] or any(_chain_cut(k) or len(k.status.reason) > 2 * NOTE_LIMIT
                                          // 3 for k in self.conclusions)):
            lines += ["", "shortened: long counterexamples and evidence (notes above) and the "
                          "chains of the conclusions; `tvswarm check --verbose` prints them in "
                          "full (`--json`: the full data)"]
        return "\n".join(lines)

    def to_markdown(self, full: tuple[str, str] | None = None) -> str:
        """The report as Markdown sections, every table row on one line: a conclusion's
        reason and chain are summarised as in the text output, and a claim or evidence
        that does not fit its cell goes to a numbered note (``[n]`` in the cell; notes cut
        as in :meth:`to_text`), below the table — or, with ``full`` = (text file, JSON
        file), in those files (the caller writes :meth:`to_text` and :meth:`to_dict`
        there), which the section links."""
        out = ["### Theorem conclusions (`tvswarm check`)", "",
               "| theorem | conclusion | final status | reason | chain |", "|---|---|---|---|---|"]
        for k in self.conclusions:
            st = k.status
            short = _conclusion_short(k).splitlines()
            chain = next((ln.strip()[len("chain: "):] for ln in short
                          if ln.strip().startswith("chain: ")), "")
            out.append(f"| {k.theorem} | {k.name} | **{st.level}** | "
                       f"{_md(_short(st.reason, 2 * NOTE_LIMIT // 3))} | {_md(chain)} |")
        notes: list[str] = []
        cut = [False]
        out += ["", "### Proof steps", "",
                "| theorem | step | verdict (step) | status (spec) | claim | evidence |",
                "|---|---|---|---|---|---|"]
        for c in self.claims:
            thm, step, verdict, status, claim, ev = _row(c, notes, False, cut)
            out.append(f"| {thm} | {step} | **{verdict}** | {status} | {_md(claim)} | "
                       f"{_md(ev)} |")
        if notes and full is None:
            out += ["", "Notes (the `[n]` of the evidence column):", "", "```text",
                    *notes, "```"]
        corrections = [c for c in self.claims if c.correction is not None]
        if corrections:
            out += ["", "Corrections found for refuted steps:", ""]
            out += [f"- {c.step}: {_md(_short(c.correction.change, CLAIM_WIDTH * 2))} → "
                    f"{c.correction.verdict}" for c in corrections]
        if full:
            text, data = full
            out += ["", f"The notes `[n]`, the corrections and the assumption report: "
                        f"[{text}]({text}) (as `tvswarm check` prints them); everything in "
                        f"full: [{data}]({data})."]
        if self.gains is not None:
            out += ["", "### Gain condition", "", "```", self.gains.to_text(), "```"]
        return "\n".join(out)


def _status(c) -> str:
    return "" if c.status is None else c.status.level


def _reading(c) -> str:
    if c.verdict != "refuted":
        return ""
    out = f" [reading: {c.reading or 'as printed'}"
    out += {True: "; the counterexample meets the paper's standing assumptions",
            False: "; the counterexample does NOT meet the paper's standing assumptions",
            None: ""}[c.standing]
    return out + "]"


def _evidence(c) -> str:
    if c.counterexample is not None and c.verdict == "refuted":
        return c.counterexample.to_text()
    return c.evidence


def _short(s: str, n: int) -> str:
    s = _one_line(s)
    return s if len(s) <= n else s[: n - 1] + "…"


#: `check` text: widths of the claim and evidence cells; longer text goes to a note
CLAIM_WIDTH, EVIDENCE_WIDTH = 60, 90
#: default (not --verbose): a note's text longer than 5/4 NOTE_LIMIT characters (or
#: NOTE_LINES lines) is cut after NOTE_LIMIT characters / NOTE_LINES lines
NOTE_LIMIT, NOTE_LINES = 400, 8
#: default: at most this many claims that do not hold are listed per conclusion chain
CHAIN_LIMIT = 6


def _one_line(s) -> str:
    return " ".join(str(s).split())


def _wrap(text: str, first: str, rest: str, width: int = 110) -> list[str]:
    import textwrap
    return textwrap.wrap(text, width, initial_indent=first, subsequent_indent=rest,
                         break_on_hyphens=False) or [first.rstrip()]


def _cut(text: str, verbose: bool, cut: list) -> str:
    """``text`` in full (``verbose``) or its first NOTE_LIMIT characters / NOTE_LINES lines,
    saying how much was left out (``cut[0]`` set)."""
    if verbose:
        return text
    lines = text.splitlines()
    if len(text) <= NOTE_LIMIT * 5 // 4 and len(lines) <= NOTE_LINES:
        return text
    short = "\n".join(lines[:NOTE_LINES])[:NOTE_LIMIT]
    cut[0] = True
    return (short.rstrip() + f" … [{len(text) - len(short)} more characters; "
            "`tvswarm check --verbose` prints it in full]")


def _row(c, notes: list, verbose: bool, cut: list) -> tuple:
    """One table row (every cell on one line); long text becomes note ``[n]``."""
    claim, ev = _one_line(c.claim), _one_line(_evidence(c))
    raw = _evidence(c)
    refuted_ce = c.verdict == "refuted" and c.counterexample is not None
    if not (refuted_ce or len(claim) > CLAIM_WIDTH or len(ev + _reading(c)) > EVIDENCE_WIDTH
            or "\n" in raw):
        return (c.theorem, c.step, c.verdict_text, _status(c), claim, ev + _reading(c))
    n = len(notes) + 1
    body = [f"[{n}] {c.theorem}, step {c.step} ({c.verdict_text}):"]
    if len(claim) > CLAIM_WIDTH:
        body += _wrap("claim: " + claim, "    ", "      ")
    label = "counterexample" if refuted_ce else "evidence"
    text = _cut(raw.strip(), verbose, cut)
    first, *more = text.splitlines() or [""]
    width = 10 ** 9 if verbose else 110
    body += _wrap(f"{label}: {first}", "    ", "      ", width=width)
    for ln in more:
        body += _wrap(ln, "      ", "      ", width=width)
    if c.verdict == "refuted":
        body += _wrap(_reading(c).strip(" []"), "    ", "      ")
    notes.append("\n".join(body))
    tag = f"[{n}] "
    cell = tag + ev
    if len(cell) > EVIDENCE_WIDTH:
        cell = cell[: EVIDENCE_WIDTH - 1] + "…"
    return (c.theorem, c.step, c.verdict_text, _status(c), _short(claim, CLAIM_WIDTH), cell)


def _chain_cut(k) -> bool:
    from collections import Counter
    counts = Counter(s for *_, s in k.steps)
    return any(n > CHAIN_LIMIT for lv, n in counts.items() if lv != "holds") \
        or len(k.status.assumes) > CHAIN_LIMIT or len(k.status.corrections) > CHAIN_LIMIT


def _names(ids, limit: int = CHAIN_LIMIT) -> str:
    ids = list(ids)
    return ", ".join(ids[:limit]) + (f", +{len(ids) - limit} more" if len(ids) > limit else "")


def _conclusion_short(k) -> str:
    """A conclusion in a few lines: level and reason, the assumptions and corrections it
    uses, and its chain summarised (size, count per status, the claims that do not hold)."""
    from collections import Counter
    st = k.status
    reason = st.reason if len(st.reason) <= 2 * NOTE_LIMIT // 3 else (
        st.reason[: 2 * NOTE_LIMIT // 3].rstrip() + " … (--verbose: in full)")
    lines = _wrap(f"{k.name}: {st.level.upper()} — {reason}", "  ", "      ")
    if st.assumes:
        lines += _wrap("assuming: " + _names(st.assumes), "      ", "        ")
    if st.corrections:
        lines += _wrap("with corrections of: " + _names(st.corrections), "      ", "        ")
    counts = Counter(s for *_, s in k.steps)
    text = f"chain: {len(k.steps)} claims, {counts.get('holds', 0)} hold"
    for lv in counts:
        if lv != "holds":
            text += f"; {lv}: " + _names([i for i, *_, s in k.steps if s == lv])
    return "\n".join(lines + _wrap(text, "      ", "        "))


def _md(s: str) -> str:
    return " ".join(str(s).split()).replace("|", "\\|")


def claim_dict(c) -> dict:
    d = {"id": c.id, "theorem": c.theorem, "step": c.step, "claim": c.claim,
         "verdict": c.verdict, "verdict_text": c.verdict_text, "scope": c.scope,
         "evidence": _evidence(c), "hypotheses": list(c.hypotheses),
         "downstream": list(c.downstream),
         "status": None if c.status is None else c.status.to_dict()}
    if c.verdict == "refuted":
        d["reading"] = c.reading or "as printed"
        d["counterexample_meets_standing_assumptions"] = c.standing
    if c.correction is not None:
        k = c.correction
        d["correction"] = {"change": k.change, "verdict": k.verdict,
                           "downstream": [list(x) for x in k.downstream],
                           "complete": k.complete, "evidence": k.evidence}
    if c.counterexample is not None:
        d["counterexample"] = {"N": c.counterexample.N, "m": c.counterexample.m,
                               "values": dict(c.counterexample.values),
                               "relation": c.counterexample.relation,
                               "lhs": c.counterexample.lhs, "rhs": c.counterexample.rhs}
    return d


def proof_claims(der: Derivation, assumptions=None, deadline=None, progress=None) -> tuple:
    from verify.theory.proofs.engine import check_proofs
    return check_proofs(der, assumptions, deadline=deadline, progress=progress)


def gain_claim(c, problem: Problem, gains: GainReport | None, metrics: dict | None,
               no_run: str = "--no-simulate"):
    """The verdict of the gain hypothesis (``T1.H.gain`` β ≥ ‖φ_i‖₁, ``T2.H.gain``
    β ≥ ‖(Π⊗I_m)Φ‖₂/√λ₂(L)) from the run and the certificate, for both theorems alike:

    * refuted if the simulated run violates it (the run is a trajectory of the spec's
      closed loop, so this is the reading the theorem needs: along the trajectories);
    * numerical if it holds at every recorded sample of the run (≥ MIN_SAMPLES samples);
    * otherwise not established.  A certified bound over the region (Remark after
      Theorem theoremswarm) is reported, but the region rests on the tracking and
      connectivity steps, so it does not by itself establish the condition."""
    from verify.theory.proofs.claims import MIN_SAMPLES, NOT_ESTABLISHED, NUMERICAL, REFUTED
    beta = problem.gains.beta
    parts, verdict = [], NOT_ESTABLISHED
    sampled = None if gains is None else gains.sampled
    n = 0 if metrics is None or "t" not in metrics else len(metrics["t"])
    if metrics is not None and problem.kernel_dynamics == "double":
        # ‖(Π⊗I)Φ‖₂/√λ₂ exists only where λ₂ was computed (sampled for a large swarm)
        n = min(n, int(metrics.get("lambda2_records", n)))
    if sampled is not None and math.isfinite(sampled):
        if beta < sampled:
            verdict = REFUTED
            parts.append(f"violated along the simulated run: the required β reaches "
                         f"{sampled:.6g} > β = {beta:g}")
        elif n >= MIN_SAMPLES:
            verdict = NUMERICAL
            parts.append(f"holds at all {n} recorded samples of one simulated run (required β "
                         f"≤ {sampled:.6g} ≤ β = {beta:g}); not proved")
        else:
            parts.append(f"only {n} recorded samples (at least {MIN_SAMPLES} needed)")
    elif metrics is None:
        parts.append(f"no simulated run ({no_run})")
    else:
        parts.append("the run gave no finite sampled value")
    if gains is not None and gains.certified is not None:
        cu = gains.certified.upper
        ok = math.isfinite(cu) and beta >= cu
        parts.append(f"certified over the region ({gains.region}): required β ≤ {cu:.6g} — "
                     + ("β meets it" if ok else "β does not meet it")
                     + " (the region comes from the Remark after Theorem theoremswarm, which "
                       "rests on the tracking and connectivity steps: not an argument on its "
                       "own)")
    ev = "; ".join(parts) + (f" | {c.evidence}" if c.evidence else "")
    return replace(c, verdict=verdict, evidence=ev, scope="",
                   reading="along the simulated trajectory (the theorem's reading)"
                   if verdict == REFUTED else "", standing=None)


def connectivity_given_gain(claims) -> tuple[str, str, str] | None:
    """(claim id, status, reason) of connectivity maintenance with the gain hypothesis
    presumed: the continuity argument of the theorem (while every initial edge is kept,
    λ₂(L(t)) ≥ λ₂(G(0)), so the gain condition with λ₂(G(0)) gives Ẇ ≤ 0, W bounded,
    and the edges are kept) needs the rest of the connectivity chain, not the gain
    hypothesis the certificate is about to decide.  None without the claim."""
    from verify.theory.proofs.claims import ASSUMED
    from verify.theory.proofs.status import propagate
    ids = {c.id for c in claims}
    for pref in ("T2", "T1"):
        cid = f"{pref}.connectivity"
        if cid in ids:
            presumed = tuple(replace(c, verdict=ASSUMED) if c.id == f"{pref}.H.gain" else c
                             for c in claims)
            st = next(c.status for c in propagate(presumed) if c.id == cid)
            return (f"{cid} (given {pref}.H.gain)", st.level, st.reason)
    return None


def law_gain_claim(c, problem: Problem, gains: GainReport | None, metrics: dict | None,
                   no_run: str = "--no-simulate"):
    """:func:`gain_claim` for the spec's law (issue 12, "Proofs per law"):

    * printed law and laws that keep the printed gain condition: :func:`gain_claim`;
    * ``extension`` (Theorem theoremswarmdouble on the internal velocity): β ≥
      ‖(Π⊗I_m)Φ‖₂/√λ₂(L) with Φ the double-integrator φ_i at z_i, sampled along the run
      (``gain_ratio_max``, :func:`verify.sim.metrics.compute_metrics`) and judged by
      :func:`gain_claim` (refuted / numerical / not established);
    * ``adaptive``: the argument needs only some constant β* ≥ ‖φ_i‖₁ along the
      trajectories (β_i(t) adapts): numerical when every recorded sample of the run has a
      finite required β (β* = its maximum), never refuted by the spec's β."""
    from verify.theory.proofs.claims import MIN_SAMPLES, NOT_ESTABLISHED, NUMERICAL
    law = problem.law
    prog = law.program(problem.dynamics)
    if prog.internal_velocity and c.id == "T2.H.gain":
        c = replace(c, claim=c.claim + " (law extension: Φ of the double-integrator φ_i at the "
                                       "internal velocity z_i)")
        return gain_claim(c, problem, gains, metrics, no_run)
    if prog.edge_gains and (law.gamma or 0) > 0 and c.id == "T1.H.gain":
        sampled = None if gains is None else gains.sampled
        n = 0 if metrics is None or "t" not in metrics else len(metrics["t"])
        if sampled is not None and math.isfinite(sampled) and n >= MIN_SAMPLES:
            return replace(c, verdict=NUMERICAL, scope="", evidence=(
                f"holds along one simulated run: max_t ‖φ_i‖₁ = {sampled:.6g} at {n} recorded "
                f"samples, so β* = {sampled:.6g} works along it (adaptive: β* need not be "
                "known); not proved for all t"))
        return replace(c, verdict=NOT_ESTABLISHED, scope="", evidence=(
            "not established: needs a bound β* on ‖φ_i‖₁ along the trajectories; "
            + (f"no simulated run ({no_run})" if metrics is None else f"{n} recorded samples")))
    return gain_claim(c, problem, gains, metrics, no_run)


class _CertifyBar:
    """A tqdm bar fed by ``update_to(done, total)`` (the certificate's progress)."""

    def __init__(self, stream):
        from tqdm import tqdm
        self.bar = tqdm(total=None, file=stream, desc="certifying the gain condition",
                        unit="bound", leave=False)

    def update_to(self, done: int, total: int) -> None:
        self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def certify_bar(stream=None) -> _CertifyBar | None:
    """The certificate's progress bar on ``stream`` (default stderr), or None when the
    stream is not a terminal (pipes and logs get no bar)."""
    import sys
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return _CertifyBar(stream) if isatty is not None and isatty() else None


def run_check(problem: Problem, *, region: Region | None = None, simulate: bool = True,
              der: Derivation | None = None, metrics: dict | None = None, x0=None,
              log=lambda msg: None, budget: float | None = None,
              progress=None, certify: bool = True, progress_bar: bool = False,
              assumptions: AssumptionReport | None = None,
              envelope: Envelope | None = None) -> CheckReport:
    """All claims of both proofs on the spec's costs, and the gain report (sampled
    along a simulated run of the spec unless ``simulate`` is False or ``metrics`` are
    given; ``certify=False`` skips the interval certificate of the gain condition, as
    ``tvswarm compare`` does).  ``progress(name)`` is called before each step check;
    ``progress_bar``: a tqdm bar on stderr for the interval certificate, shown only when
    stderr is a terminal (:func:`certify_bar`).  ``assumptions``: a report computed
    before (or ``skipped_report`` for --no-checks).
    A failed simulation (e.g. the x* Newton solve for a non-quadratic cost) is reported,
    never raised.

    ``budget`` (seconds; None or 0: none): everything runs inside
    :func:`symbolic.guard.budget` — the proof steps, the simulated run and the interval
    certificate honour the one deadline in any thread (``tvswarm compare`` runs the law
    proofs in a worker thread).  A step the budget (or a size limit, or the memory wall)
    stops is "not established (budget: ...)" / "(size: ...)", the steps after it too,
    and the rest of the report stands; a run not finished by then is left behind (no
    sampled values) and the certificate is skipped or stopped (the notes say which).
    Work after the deadline is the report itself (claim propagation, the sampled gain
    values): the report returns within seconds of it.  Safe to call from worker threads;
    an enclosing command budget, if earlier, holds (:func:`symbolic.guard.budget`).

    ``region`` may be :class:`~verify.theory.gains.RunRegion` (``--region run``): the
    certificate's region is then the simulated run's envelope (``envelope``, or the run
    made here), widened by its factor."""
    start = time.monotonic()
    deadline = None if not budget else start + budget
    notes: list[str] = []
    no_run = "--no-simulate" if not simulate else "none was given"   # why there is no run
    with guard.budget(budget or None):
        der = der or derive(problem)
        assumptions = assumptions if assumptions is not None else check_assumptions(der)
        if assumptions.skipped:
            notes.append("assumption checks skipped (--no-checks): no verdict on as1, the "
                         "premise, g_i or x* was computed; the claims resting on them are not "
                         "established")
        log(f"[{problem.name}] checking proof steps ...")
        try:
            claims = proof_claims(der, assumptions, deadline, progress)
        except guard.Undecided as exc:     # outside any step: no claim list to keep
            claims = ()
            notes.append(f"the proof steps were not checked: {exc.unknown}")
        if _out_of_time(deadline):
            notes.append(f"time budget{f' of {budget:g} s' if budget else ''} exhausted: the "
                         "checks that did not finish are 'not established (budget)'")
        if not simulate:
            no_run = "--no-simulate"
        elif metrics is None and _out_of_time(deadline):
            no_run = "the time budget ran out before it"
        if simulate and metrics is None and not _out_of_time(deadline):
            log(f"[{problem.name}] simulating for the sampled gain condition ...")
            before = len(notes)
            metrics, x0, envelope = _simulate(problem, der, assumptions, log, notes)
            if metrics is None:
                no_run = notes[-1] if len(notes) > before else "the run gave no values"
        connectivity = connectivity_given_gain(claims)
        if not _out_of_time(deadline):
            region = _region_of_run(region, envelope, notes)
            gains = _gains(problem, der, assumptions, region, metrics, x0, certify,
                           connectivity, progress_bar, log, notes, envelope)
        else:
            if certify:
                notes.append("gain certificate skipped: time budget exhausted (the sampled "
                             "gain values are reported)")
            gains = _sampled_gains(der, assumptions, _region_of_run(region, None, notes),
                                   metrics, x0, notes)
    claims = tuple(law_gain_claim(c, problem, gains, metrics, no_run)
                   if c.id in ("T1.H.gain", "T2.H.gain") else c for c in claims)
    if problem.law.program(problem.dynamics).estimator is not None:
        # the estimator's own gain hypotheses decide; the paper's gain report is not
        # about this law (verify.theory.proofs.estimator)
        from verify.theory.proofs.estimator import run_claim
        claims = tuple(run_claim(c, problem, metrics, no_run) for c in claims)
        gains = None
        notes.append("law estimator: the paper's gain condition (beta >= |phi_i|_1) is not "
                     "this law's; its own, E.H.gain, is judged along the run")
    from verify.theory.proofs.status import propagate
    claims = propagate(claims)
    return CheckReport(problem, claims, gains, assumptions, tuple(notes))


def _out_of_time(deadline: float | None) -> bool:
    return guard.exhausted() or (deadline is not None and time.monotonic() >= deadline)


def _simulate(problem, der, assumptions, log, notes):
    """(metrics, x0, envelope) of a simulated run (:func:`~verify.theory.gains.run_envelope`),
    or (None, None, None) with a note: a failed run, or one not finished within the
    command's budget.  Under a budget the run (C, compiler,
    the C loop) happens in a daemon thread the report waits for until the budget ends
    (a C loop cannot be interrupted; a run not finished then is left to end on its own,
    its result unused, its folder removed at exit)."""
    import atexit
    import shutil
    from verify.sim.pipeline import run_spec
    box: dict = {}
    tmp = tempfile.mkdtemp(prefix="tvswarm-check-")

    def cleanup():
        shutil.rmtree(tmp, ignore_errors=True)
    atexit.register(cleanup)                       # also for a run left behind

    def work():
        try:
            r = run_spec(problem, Path(tmp), der=der, log=log, assumptions=assumptions)
            tr = r.trajectory
            box["value"] = (r.metrics.values, tr.x[0],
                            run_envelope(der, assumptions, tr.t, tr.x, tr.v))
        except BaseException as exc:       # noqa: BLE001 - reported below, never raised
            box["error"] = exc
        finally:
            cleanup()
    left = guard.remaining()
    if left is None:                               # no budget: the run in this thread
        work()
        th = None
    else:
        th = threading.Thread(target=work, name="tvswarm-check-run", daemon=True)
        th.start()
        th.join(left)
    if th is None or not th.is_alive():
        atexit.unregister(cleanup)
    exc = box.get("error")
    if (th is not None and th.is_alive()) or isinstance(exc, guard.Undecided):
        why = ("did not finish within the time budget" if th is not None and th.is_alive()
               else f"was stopped ({exc.unknown})")
        notes.append(f"the simulated run {why}: no sampled gain values (the gain hypothesis "
                     "is not established by a run)")
        return None, None, None
    if isinstance(exc, (RuntimeError, ValueError, ArithmeticError, FloatingPointError)):
        notes.append(f"the simulation failed ({type(exc).__name__}: {exc}); no sampled "
                     "gain values (the gain hypothesis is not established by a run)")
        return None, None, None
    if exc is not None:
        raise exc
    return box["value"]


def _region_of_run(region, envelope, notes):
    """``region``, with a :class:`RunRegion` request replaced by the run's envelope
    region (or, without a run, by the default region, with a note saying so)."""
    if not isinstance(region, RunRegion):
        return region
    if envelope is None:
        notes.append("--region run: no simulated run, so the default region is used")
        return None
    return envelope_region(envelope, region.scale)


def _gains(problem, der, assumptions, region, metrics, x0, certify, connectivity,
           progress_bar, log, notes, envelope=None):
    """The gain report; the interval certificate runs under :mod:`symbolic.guard` (the
    command's budget, the memory wall): stopped, it is "not established (budget: ...)"
    and the report keeps the sampled values."""
    from verify.theory.proofs.bounded import run_bounded, stopped_text
    log(f"[{problem.name}] certifying the gain condition (interval branch and bound) ...")
    bar = certify_bar() if progress_bar and certify else None
    try:
        gains = run_bounded(gain_report, der, assumptions, region=region or default_region(der),
                            metrics=metrics, x0=x0, certify=certify,
                            connectivity=connectivity, envelope=envelope,
                            progress=None if bar is None else bar.update_to,
                            op="gain certificate")
    except (ValueError, ArithmeticError, NotImplementedError, TypeError) as exc:
        notes.append(f"the gain certificate failed ({type(exc).__name__}: {exc})")
        return None
    finally:
        if bar is not None:
            bar.close()
    if isinstance(gains, guard.Unknown):
        notes.append(f"gain certificate {stopped_text(gains)}; the sampled gain values are "
                     "reported")
        return _sampled_gains(der, assumptions, region, metrics, x0, notes)
    return gains


def _sampled_gains(der, assumptions, region, metrics, x0, notes):
    """The gain report without the certificate (the run's sampled values, λ₂ bounds):
    cheap, computed past the budget (:func:`symbolic.guard.exempt`; each guarded call's
    own limits hold)."""
    try:
        with guard.exempt():
            return gain_report(der, assumptions, region=region or default_region(der),
                               metrics=metrics, x0=x0, certify=False)
    except (ValueError, ArithmeticError, NotImplementedError, TypeError,
            guard.Undecided) as exc:
        notes.append(f"the gain report failed ({type(exc).__name__}: {exc})")
        return None
