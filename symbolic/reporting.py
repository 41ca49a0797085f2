"""The one protocol every report object follows: ``to_text()`` (what a terminal shows),
``to_dict()`` (JSON-ready: str, float, int, bool, None, lists and dicts only) and
``to_markdown()`` (a block for report.md).  Assumption verdicts, diagnoses, gain and
check reports, property results and proof counterexamples all implement it."""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Report(Protocol):
    def to_text(self) -> str: ...

    def to_dict(self) -> dict: ...

    def to_markdown(self) -> str: ...


class TextAsMarkdown:
    """Mixin: ``to_markdown`` shows ``to_text`` as a fenced block (for reports whose
    text is already a fixed-width table)."""

    def to_markdown(self) -> str:
        return "```\n" + self.to_text() + "\n```"   # type: ignore[attr-defined]


def budget_text(unknown) -> str:
    """How a verdict reads when a guarded step (:mod:`symbolic.guard`) did not finish:
    ``"not established (budget): simplify ran out (deadline 5 s)"`` -- never a success."""
    return f"not established (budget): {unknown.op} ran out ({unknown.reason})"
