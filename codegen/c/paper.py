"""How generated C cites the paper (S. Rahili, W. Ren, S. Ghapani, "Distributed Convex
Optimization of Time-Varying Cost Functions with Swarm Tracking Behavior for
Continuous-time Dynamics").

tvswarm's Python docstrings name the paper's results by their LaTeX labels (Eq.
usingleswarm, Theorem theoremswarmdouble, Definition defswarm); a user of the generated
C has the paper, not its source, so every comment of generated C names them by the
printed equation number (counted from the paper's numbered equations) or by a plain
description.  :data:`CITATIONS` is the one table: the templates get it as fields
(``${eq_ref}``, ``${law_formula}``) and the printers call :func:`cite` /
:func:`cite_text`.  ``tests/test_header_style.py`` fails if a generated file contains
one of :data:`LABELS`.
"""

from __future__ import annotations

import re

#: every ``\label{...}`` of the paper's LaTeX source
LABELS: tuple[str, ...] = (
    "sec:introduction", "sec:notation", "lem-intro-gradzero", "eigvalue", "schur", "as1",
    "sec:single", "single", "teamcost", "xstar1", "costdis", "usingleswarm", "defswarm",
    "theoremswarm", "local2", "rondVijrelation", "xvoptimal", "xvbound",
    "Remarkboundsingle", "Remarksingle2", "sec:double", "double", "uswarm",
    "theoremswarmdouble", "closeloopswarm", "errorsysswarm", "dwswarmdbl", "sgnnorm",
    "sec:sim", "costfunc1", "sgldisfig", "costfunc3", "dblswarmfig", "sec:conclusions",
)

#: LaTeX label -> how a generated comment names it (equation numbers as printed:
#: the paper numbers its displayed equations (1), (2), ... in order)
CITATIONS: dict[str, str] = {
    "single": "Eq. (1)",
    "usingleswarm": "Eq. (5)",
    "double": "Eq. (10)",
    "uswarm": "Eq. (11)",
    "sgnnorm": "Eq. (15)",
    "as1": "the paper's convexity assumption, Sec. II",
    "defswarm": "the paper's definition of V_ij, Sec. III",
    "theoremswarm": "the paper's single-integrator theorem, Sec. III",
    "theoremswarmdouble": "the paper's double-integrator theorem, Sec. IV",
}

#: the two control laws as formulas (label -> u_i)
LAW_FORMULAS: dict[str, str] = {
    "usingleswarm": "u_i = -alpha sum_j dV_ij/dx_i - beta sgn(sum_j dV_ij/dx_i) + phi_i",
    "uswarm": ("u_i = -sum_j dV_ij/dx_i - alpha sum_j (v_i - v_j) "
               "- beta sum_j sgn(v_i - v_j) + phi_i"),
}


def cite(label: str) -> str:
    """The text of generated C for the paper's ``label`` (KeyError for a label the
    table does not have)."""
    return CITATIONS[label]


def law_label(problem) -> str:
    """The label of the law the control layer writes (the internal velocity of law
    ``extension`` runs the double integrator's)."""
    return "uswarm" if problem.kernel_dynamics == "double" else "usingleswarm"


_KINDS = r"(?:Eq\.|Eqs\.|Theorem|Theorems|Definition|Assumption|Remark|Lemma)"
_NAMES = "|".join(sorted((re.escape(k) for k in CITATIONS), key=len, reverse=True))
#: labels that are no English or C word, so a bare ``(label)`` is a reference
#: (``(double)`` is a cast)
_BARE = "|".join(k for k in CITATIONS if k not in ("single", "double"))
_REF = re.compile(rf"{_KINDS}\s+\((?P<a>{_NAMES})\)|\((?P<c>{_BARE})\)"
                  rf"|{_KINDS}\s+(?P<b>{_NAMES})\b")


def cite_text(text: str) -> str:
    """``text`` with every label reference (``Eq. (uswarm)``, ``Eq. uswarm``,
    ``Theorem theoremswarmdouble``, ``(usingleswarm)``) replaced by :func:`cite`."""
    return _REF.sub(lambda m: cite(m.group("a") or m.group("b") or m.group("c")), text)
