"""The README and the documentation (docs/): what they must be beyond their examples,
which run as tests themselves (the repository's conftest.py, Sybil).

* README.md is a short guide: at most 200 lines, no dated measurements, no load
  averages, no issue numbers (those live in docs/results/, dated).
* Every TOML spec shown whole (a block that starts with ``name =``) is a valid spec.
* Every page under docs/ is in the site's navigation (mkdocs.yml), and every page the
  navigation names exists (``make docs`` is strict about both; this checks it without
  building).
* The ARM runner is named as Debian installs it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from symbolic.spec import parse_spec

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = sorted(p for p in (ROOT / "docs").rglob("*.md") if "_gen" not in p.parts)
TOML = re.compile(r"```toml\n(name = .*?)```", re.S)


def test_readme_is_a_short_guide():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text), "a dated measurement"
    assert not re.search(r"load average|\bload \d", text, re.I)
    assert not re.search(r"\bissue \d+", text, re.I)
    for target in ("make demo", "make test", "make docs", "docs/tutorials/first-hour.md",
                   "```python\n>>> "):
        assert target in text, target


@pytest.mark.parametrize("page", [README, *PAGES], ids=lambda p: str(p.relative_to(ROOT)))
def test_every_whole_spec_shown_is_valid(page):
    for block in TOML.findall(page.read_text(encoding="utf-8")):
        parse_spec(block)


def test_the_navigation_lists_every_page():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8").split("\nnav:\n", 1)[1]
    listed = set(re.findall(r"([\w/-]+\.md)\s*$", nav, re.M))
    have = {str(p.relative_to(ROOT / "docs")) for p in PAGES}
    assert listed == have, (sorted(have - listed), sorted(listed - have))


def test_docs_name_the_runner_debian_installs():
    """Debian's qemu-user-static installs qemu-arm-static; the docs say so wherever they
    name the package, and the toolchain accepts it."""
    from codegen.toolchain import ARM_LINUX
    assert "qemu-arm-static" in ARM_LINUX.runners and "qemu-user-static" in ARM_LINUX.package
    named = [f for f in [README, *PAGES] if "qemu-user-static" in f.read_text(encoding="utf-8")]
    assert named
    for f in named:
        assert "qemu-arm-static" in f.read_text(encoding="utf-8"), f
