"""Mechanical checks of every step of the paper's proofs (Theorems theoremswarm and
theoremswarmdouble) and Remarks: :func:`check_proofs` returns one
:class:`Claim` per step with its verdict, evidence, counterexample and correction."""

from .claims import Claim, CheckResult, Correction, Counterexample, VERDICTS
from .checks import recheck
from .engine import check_proofs, check_step, render_table

__all__ = ["Claim", "CheckResult", "Correction", "Counterexample", "VERDICTS", "check_proofs",
           "check_step", "recheck", "render_table"]
