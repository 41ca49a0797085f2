"""What every command shares: the exit-code exceptions and the repeated options
(``--t-end``, ``--dt``, ``--integrator``, ``--backend``, ``--region``, ``--force``).

Exit codes: 0 success, 1 a check failed (:class:`CheckFailed`), 2 bad input
(:class:`UsageError`, :class:`symbolic.spec.SpecError`, :class:`symbolic.expr.ExprError`),
130 interrupted.
"""

from __future__ import annotations

import argparse
import math

#: the registry names of codegen.emit.BACKENDS and symbolic.law.BLOCKS / SMOOTHINGS,
#: written out so that building a parser imports no SymPy (tests/test_cli_startup.py
#: checks that they are the registries')
BACKENDS = ("sympy", "casadi")
LAW_BLOCKS = ("paper", "pairwise", "extension", "estimator", "estimator-consensus",
              "boundary-atan", "boundary-sat", "boundary-tanh", "adaptive", "weighted")
LAW_SMOOTHINGS = ("boundary-atan", "boundary-sat", "boundary-tanh")

#: each command's one-line help: ``tvswarm --help`` lists them without importing a command
COMMAND_HELP = {
    "derive": "derive every controller term per agent, with assumption verdicts",
    "eval": "numeric values of the terms of one agent at one point",
    "codegen": "write the spec's controllers as C99 (NAME.h, NAME.c, Makefile)",
    "simulate": "simulate the closed loop in C; metrics.json, trajectory and plots",
    "compare": "run the same start under several control laws",
    "check": "check every step of both proofs and the gain condition",
    "paper": "both examples of the paper's Section V end to end",
    "sweep": "sweep gains over a grid x seeds on Dask; runs.csv and heat maps",
    "fuzz": "property-test a spec: random starts and perturbations, shrunk counterexamples",
    "export": "export the controller as a CasADi Function or as FMUs",
}

INTEGRATORS = ("euler", "implicit-sgn", "implicit-sgn-coupled")


#: every exit code of ``tvswarm``, with its meaning (docs/reference/errors.md is generated
#: from this table)
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_CODES: dict[int, str] = {
    EXIT_OK: "success; for `check`, no failure by its `--fail-on` rule (or `--report-only`)",
    EXIT_FAILED: "a check ran and failed: `eval`, SymPy and CasADi disagree by more than 1e-10; "
                 "`check`, a failure by `--fail-on` (default `gains,conclusions,steps`); "
                 "`simulate`, the run failed (collision, lost initial edge, non-finite value); "
                 "`fuzz`, counterexamples found; `codegen --report`, the object needs more "
                 "than libm",
    EXIT_BAD_INPUT: "bad input, with one line `tvswarm: error: ...` naming the key, agent or "
                    "token; also a spec whose φ_i is undefined (refused before anything runs, "
                    "with the diagnosis)",
    EXIT_INTERRUPTED: "interrupted by Ctrl-C or SIGTERM; the previous output is left intact",
}


class UsageError(ValueError):
    """Bad command-line input (exit code 2)."""


class CheckFailed(RuntimeError):
    """A check that ran and failed (exit code 1)."""


def floats(text: str, name: str) -> list[float]:
    """Comma-separated numbers of option ``name``."""
    try:
        vals = [float(s) for s in text.split(",") if s.strip() != ""]
    except ValueError:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}")
    return vals


def require_positive(args: argparse.Namespace, *names: str) -> None:
    """Each option in ``names`` (attribute names, e.g. ``t_end``) is None or finite > 0."""
    for name in names:
        val = getattr(args, name, None)
        if val is not None and not (0 < val < math.inf):
            raise UsageError(f"--{name.replace('_', '-')}: must be a finite number > 0, got {val}")


def add_spec(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="TOML spec file")


def add_horizon(p: argparse.ArgumentParser, *, t_end_help: str = "override simulation.t_end",
                dt_help: str = "override simulation.dt") -> None:
    p.add_argument("--t-end", type=float, default=None, metavar="T", help=t_end_help)
    p.add_argument("--dt", type=float, default=None, metavar="DT", help=dt_help)


def add_integrator(p: argparse.ArgumentParser) -> None:
    p.add_argument("--integrator", choices=INTEGRATORS, default=None,
                   help="override simulation.integrator")


def add_backend(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=BACKENDS, default="sympy",
                   help="C backend for the controller (default sympy: fused constant-"
                        "Hessian kernels, smaller C that compiles faster; casadi: C "
                        "source in a fraction of the time, no SymPy derivation for the "
                        "kernels)")


def add_scalar(p: argparse.ArgumentParser) -> None:
    """``--scalar {double,float}``: the C type the controller is built in."""
    from codegen.c.literals import SCALARS
    p.add_argument("--scalar", choices=SCALARS, default="double",
                   help="C scalar type the controller is built in (default double; "
                        "float: the same .h/.c compiled with -DNAME_FLOAT, float "
                        "literals and sinf/sqrtf/..., no promotion to double)")


def add_force(p: argparse.ArgumentParser, what: str = "DIR") -> None:
    p.add_argument("--force", action="store_true",
                   help=f"replace {what} if it exists and is not empty (build caches never need it)")


def add_region(p: argparse.ArgumentParser, help: str, run: bool = False) -> None:
    p.add_argument("--region", default=None,
                   metavar="ball[:RADIUS]|box[:HALF]" + ("|run[:FACTOR]" if run else ""), help=help)


def parse_region(text: str | None, run: bool = False) -> tuple[str, float | None] | None:
    """``--region``: ("ball" | "box" | "run" where ``run`` allows it, the radius or
    factor, or None for the default), or None when not given."""
    if text is None:
        return None
    kind, _, value = text.partition(":")
    kinds = ("ball", "box", "run") if run else ("ball", "box")
    if kind not in kinds:
        raise UsageError("--region: expected ball[:RADIUS], box[:HALF_WIDTH]"
                         + (" or run[:FACTOR]" if run else "") + f", got {text!r}")
    try:
        radius = float(value) if value else None
    except ValueError:
        raise UsageError(f"--region: {value!r} is not a number") from None
    if radius is not None and not (math.isfinite(radius) and radius > 0):
        raise UsageError(f"--region: {value!r} must be a finite number > 0")
    return kind, radius


def add_no_checks(p) -> None:
    """``--no-checks``: skip the assumption checks (never reported as holding)."""
    p.add_argument("--no-checks", action="store_true",
                   help="skip the assumption checks (as1, premise, g_i, defswarm, x*): faster; the output says that no verdict was computed")


#: default ``--budget`` (seconds) of the checks that run beside a command's main output
#: (derive, simulate, fuzz); ``check``, ``compare`` and ``paper`` set their own
CHECKS_BUDGET = 5.0


def add_budget(p, default: float, what: str) -> None:
    """``--budget SECONDS``: the wall for ``what`` (symbolic.guard); 0: no limit."""
    p.add_argument("--budget", type=float, default=default, metavar="SECONDS",
                   help=f"time budget for {what} (default {default:g} s; 0: no limit): what "
                        f"has not finished by then is 'not established (budget)', the rest "
                        f"stands, and the command's main output is produced anyway")


def budget_seconds(args) -> float | None:
    """``--budget`` checked: None for no limit (0), else the seconds."""
    b = getattr(args, "budget", None)
    if b is None:
        return None
    if not (b >= 0) or b == float("inf"):
        raise UsageError(f"--budget: must be a finite number of seconds >= 0 (0: no limit), "
                         f"got {b}")
    return b or None
