"""The ``tvswarm`` command line: the only place that parses argv.

One module per command (``derive``, ``evaluate`` for ``eval``, ``codegen``, ``simulate``,
``compare``, ``check``, ``paper``, ``sweep``, ``fuzz``, ``export``), each with ``add_parser(subparsers)`` and
``run(args) -> exit code``; the options they share live in :mod:`verify.cli.options`.

Exit codes: 0 success, 1 a check failed (e.g. SymPy and CasADi disagree, a golden
file differs), 2 bad input (one-line error naming the key, agent or token), 130
interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from typing import Sequence

from .options import (COMMAND_HELP, EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED,
                      CheckFailed, UsageError)

#: command name -> its module under verify.cli (imported when its parser is built: a
#: command's first result should not wait for the other commands' imports)
COMMANDS = {"derive": "derive", "eval": "evaluate", "codegen": "codegen",
            "simulate": "simulate", "compare": "compare", "check": "check",
            "paper": "paper", "sweep": "sweep", "fuzz": "fuzz", "export": "export"}

__all__ = ["CheckFailed", "UsageError", "build_parser", "command_parser", "main"]


def build_parser(only: str | None = None, *, listing: bool = False) -> argparse.ArgumentParser:
    """The parser of every command, or only of the command ``only`` (a key of
    :data:`COMMANDS`; then only its module is imported).  ``listing``: the commands'
    names and one-line help only (``tvswarm --help``, no command module imported)."""
    p = argparse.ArgumentParser(
        prog="tvswarm",
        description="Symbolic verification and C code generation for distributed convex "
                    "optimization with swarm tracking (Rahili, Ren, Ghapani).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module in COMMANDS.items():
        if listing:
            sub.add_parser(name, help=COMMAND_HELP[name])
        elif only is None or name == only:
            importlib.import_module(f"{__name__}.{module}").add_parser(sub)
    return p


def command_parser(name: str) -> argparse.ArgumentParser:
    """The parser of the command ``name`` (a key of :data:`COMMANDS`) alone: its
    ``format_help()`` is ``tvswarm NAME --help`` (docs/reference/cli.md is generated from
    it)."""
    p = argparse.ArgumentParser(prog="tvswarm")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    importlib.import_module(f"{__name__}.{COMMANDS[name]}").add_parser(sub)
    return sub.choices[name]


def _show_spec_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Spec warnings (e.g. a declared parameter no cost uses) as one stderr line."""
    print(f"tvswarm: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = argv[0] if argv and argv[0] in COMMANDS else None
    # no command: argparse prints the listing (--help) or an error, and exits
    args = build_parser(command, listing=command is None).parse_args(argv)
    from symbolic.expr import ExprError      # SymPy: imported once a command runs
    from symbolic.spec import SpecError
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_spec_warning
            return args.func(args)
    except (SpecError, ExprError, UsageError) as exc:
        print(f"tvswarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except CheckFailed as exc:
        print(f"tvswarm: check failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("tvswarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
