"""Per-law proofs of ``tvswarm compare``: each law's own proof (``tvswarm check`` on the
law's closed loop, on its simulated run: the sampled gain values, no new simulation,
no interval certificate), cached by law and spec, and run in a worker thread while the
next law simulates.

Every proof runs inside the command's budget (:func:`symbolic.guard.budget`, set by the
caller): steps that did not finish are "not established (budget)" and listed in the
summary's ``budget`` entry; the rest stands.  A complete summary (nothing cut by a
budget or a size limit) is kept in the assumption cache folder
(:func:`symbolic.check_cache.cache_dir`) under a key of the spec content the checks
read, the law, the gains, the run's sampled values and the checking code
(verify/theory and the symbolic check code), so the same law on the same spec is proved
once; a partial one never is.
"""

from __future__ import annotations

import hashlib
import json
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

from symbolic import check_cache, guard
from symbolic.law import Law, proof_needs
from verify.sim.pipeline import RunResult

_MEMO: dict[str, dict] = {}
#: metrics of the run that the proof does not read and that differ between runs
_VOLATILE = frozenset({"wall_seconds", "agent_steps_per_second"})
_THEORY = Path(__file__).resolve().parents[1] / "theory"
_CODE: str | None = None


def proof_status(law: Law, why: str = "--no-proof") -> dict:
    """The proof entry when the per-law check is skipped (``--no-proof``)."""
    return {"status": f"not checked ({why})", "needs": proof_needs(law)}


def _budget_cut(c) -> bool:
    return c.verdict == "not established" and "budget" in f"{c.evidence} {c.scope}"


def proof_summary(report, law: Law) -> dict:
    """compare.json's ``proof`` from a :class:`verify.theory.check_report.CheckReport`
    of the law's own proof (verdict counts, open and refuted step ids, the steps the
    budget cut short, conclusions)."""
    claims = report.claims
    count = lambda v: sum(1 for c in claims if c.verdict == v)
    return {"proved": count("proved"), "checked": count("checked"),
            "refuted": count("refuted"), "numerical": count("numerical"),
            "assumed": count("assumed"), "not_applicable": count("not applicable"),
            "open": [c.id for c in claims if c.verdict == "not established"],
            "budget": [c.id for c in claims if _budget_cut(c)],
            "refuted_steps": [c.id for c in claims if c.verdict == "refuted"],
            "conclusions": {k.name: k.status.level for k in report.conclusions},
            "needs": proof_needs(law)}


def _code_hash() -> str:
    global _CODE
    if _CODE is None:
        h = hashlib.sha256(check_cache.code_hash().encode())
        for f in sorted(_THEORY.rglob("*.py")):
            h.update(str(f.relative_to(_THEORY)).encode())
            h.update(f.read_bytes())
        h.update(Path(__file__).read_bytes())
        _CODE = h.hexdigest()
    return _CODE


def proof_key(r: RunResult) -> str:
    """The cache key of the law proof on run ``r``: the spec content the checks read
    (law included), the gains, the run's sampled values and initial state, the code."""
    sampled = {k: v for k, v in sorted(r.metrics.values.items()) if k not in _VOLATILE}
    doc = json.dumps([check_cache.spec_key(r.problem), asdict(r.problem.gains), sampled,
                      r.trajectory.x[0].tolist(), _code_hash()], sort_keys=True, default=repr)
    return "proof-" + hashlib.sha256(doc.encode()).hexdigest()


def law_proof(r: RunResult, log=print, share: int = 1) -> dict:
    """The per-law check on the run ``r`` (cached; a failure is reported in the entry,
    never raised), within ``1/share`` of what is left of the command's budget (``share``:
    the proofs not yet started, this one included), so the first law cannot spend the
    time of the others."""
    from verify.theory.check_report import run_check
    key = proof_key(r)
    hit = _MEMO.get(key) or check_cache.load(key)
    if hit is not None:
        log(f"[{r.problem.name}] the proof of law {r.problem.law.label}: cached")
        return hit
    log(f"[{r.problem.name}] checking the proof of law {r.problem.law.label} ...")
    before = guard.unknown_count()
    left = guard.remaining()
    try:
        rep = run_check(r.problem, der=r.derivation, metrics=r.metrics.values,
                        x0=r.trajectory.x[0], simulate=False, certify=False,
                        budget=None if left is None else max(left / max(share, 1), 1e-3))
    except guard.Undecided as exc:
        return {"status": f"not established ({exc.unknown.reason})",
                "needs": proof_needs(r.problem.law)}
    except (ValueError, ArithmeticError, RuntimeError, NotImplementedError, TypeError) as exc:
        return {"status": f"check failed ({type(exc).__name__}: {exc})",
                "needs": proof_needs(r.problem.law)}
    out = proof_summary(rep, r.problem.law)
    if not out["budget"] and guard.unknown_count() == before:
        _MEMO[key] = out
        check_cache.store(key, out)
    return out


class ProofRunner:
    """Law proofs in one worker thread, beside the simulations of the main thread
    (which run :func:`symbolic.guard.exempt`: the budget is the proofs')."""

    def __init__(self, log=print, total: int = 1):
        self.log = log
        self.total = total                 # proofs this runner will be given
        self._started = 0
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="tvswarm-proof")
        self._jobs: dict[str, Future] = {}

    def _prove(self, r: RunResult) -> dict:
        share = max(self.total - self._started, 1)     # one worker: no race on the count
        self._started += 1
        return law_proof(r, self.log, share)

    def submit(self, name: str, r: RunResult) -> None:
        self._jobs[name] = self._pool.submit(self._prove, r)

    def result(self, name: str) -> dict:
        return self._jobs[name].result()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._pool.shutdown(wait=True, cancel_futures=True)
        return False
