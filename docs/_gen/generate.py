"""The generated parts of the reference pages (see hooks.py): each function returns
Markdown made from the code, never from a copy of it."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(head: tuple[str, ...], rows) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def cli(_arg=None) -> str:
    """`tvswarm --help` and every command's `--help`, from the argparse parsers."""
    os.environ["COLUMNS"] = "100"            # argparse wraps at the terminal width
    from verify.cli import COMMANDS, build_parser, command_parser
    top = build_parser(listing=True).format_help()     # what `tvswarm --help` prints
    parts = ["## tvswarm", "", "```text", top.rstrip(), "```"]
    for name in COMMANDS:
        parts += ["", f"## tvswarm {name}", "", "```text",
                  command_parser(name).format_help().rstrip(), "```"]
    return "\n".join(parts)


def _default(value) -> str:
    from symbolic.schema import REQUIRED
    if value is REQUIRED:
        return "**required**"
    if value is None:
        return "—"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, tuple):
        return "`[" + ", ".join(map(str, value)) + "]`"
    return f"`{value!r}`"


def spec_schema(_arg=None) -> str:
    """Every table of a spec and its keys, from symbolic.schema.TABLES."""
    from symbolic.schema import TABLES
    parts = []
    for t in TABLES:
        title = "The top level" if not t.name else f"`[{t.name}]`"
        parts += [f"### {title}", "", t.meaning[0].upper() + t.meaning[1:] + ".", "",
                  _table(("key", "type", "default", "meaning"),
                         ((f"`{k.name}`", k.kind, _default(k.default), k.meaning)
                          for k in t.keys)), ""]
    return "\n".join(parts)


def expressions(_arg=None) -> str:
    """The expression language's functions and constants, from symbolic.expr."""
    from symbolic.expr import CONSTANTS, FUNCTIONS
    return (f"Functions (one argument each): {', '.join(f'`{f}`' for f in sorted(FUNCTIONS))}. "
            f"Constants: {', '.join(f'`{c}`' for c in sorted(CONSTANTS))}.")


def law_blocks(_arg=None) -> str:
    """Every block of the [law] table, with what its proof needs and what the agent uses."""
    from symbolic.law import (BLOCKS, INFORMATION, MODIFIERS, PLACEMENTS, PROOF_NEEDS,
                              SINGLE_ONLY, SMOOTHINGS)
    kind = {**{b: "placement" for b in PLACEMENTS}, **{b: "smoothing" for b in SMOOTHINGS},
            **{b: "modifier" for b in MODIFIERS}}
    return _table(("block", "kind", "dynamics", "what agent i uses", "what its proof needs"),
                  ((f"`{b}`", kind[b], "single" if b in SINGLE_ONLY else "single, double",
                    INFORMATION[b], PROOF_NEEDS[b]) for b in BLOCKS))


def header(arg: str) -> str:
    """A golden header of generated/ (``arg``: its path under generated/), verbatim."""
    path = ROOT / "generated" / arg
    return f"```c\n{path.read_text(encoding='utf-8').rstrip()}\n```"


def exit_codes(_arg=None) -> str:
    """The exit codes of tvswarm, from verify.cli.options.EXIT_CODES."""
    from verify.cli.options import EXIT_CODES
    return _table(("exit code", "meaning"), ((f"**{c}**", m) for c, m in EXIT_CODES.items()))


def claims(_arg=None) -> str:
    """The catalogue of proof claims, from the claims lists (not checked here)."""
    from verify.theory.proofs.engine import catalogue
    from verify.theory.proofs.status import premises_of
    cat = catalogue()
    prem = premises_of(cat)
    parts, theorem = [], None
    for c in cat:
        if c.theorem != theorem:
            theorem = c.theorem
            parts += ["", f"### {theorem}", "", "| id | step | claim | hypotheses | rests on | "
                      "checker |", "|---|---|---|---|---|---|"]
        parts.append("| " + " | ".join(_cell(x) for x in (
            f"`{c.id}`", c.step, c.claim, ", ".join(c.hypotheses) or "—",
            ", ".join(f"`{p}`" for p in prem.get(c.id, ())) or "—",
            f"`{c.checker}`" if c.checker else "—")) + " |")
    return "\n".join(parts).lstrip()


GENERATORS = {"cli": cli, "spec-schema": spec_schema, "expressions": expressions,
              "law-blocks": law_blocks, "header": header, "exit-codes": exit_codes,
              "claims": claims}


def render(name: str, arg: str | None) -> str:
    if name not in GENERATORS:
        raise KeyError(f"docs: unknown generated part {name!r} (known: {', '.join(GENERATORS)})")
    return GENERATORS[name](arg)
