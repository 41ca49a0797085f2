"""Golden files: the committed C under generated/ must equal what the current code
generates from examples/*.toml.

To accept a deliberate change of the generated code, rewrite the golden files with

    TVSWARM_UPDATE_GOLDEN=1 python -m pytest tests/test_golden.py

(or ``python -m codegen.regenerate``) and commit generated/.
"""

from __future__ import annotations

import os

import pytest

from codegen.emit import BACKENDS, backend_config
from codegen.regenerate import (ROOT, EXAMPLES, committed, differences, render, run,
                                targets, unified_diff, write)

UPDATE = os.environ.get("TVSWARM_UPDATE_GOLDEN") == "1"

_DERIVATIONS: dict[str, object] = {}


def _derivation(example: str):
    if example not in _DERIVATIONS:
        from symbolic.derive import derive
        from symbolic.spec import load_spec
        _DERIVATIONS[example] = derive(load_spec(ROOT / "examples" / f"{example}.toml"))
    return _DERIVATIONS[example]


@pytest.mark.parametrize("target", targets(), ids=lambda t: t.folder.relative_to(ROOT).as_posix())
def test_generated_matches_golden(target, need_golden_casadi) -> None:
    """Every committed folder: the run-time form of each example (one of them,
    weighted_params, has cost parameters) and the compiled-in form of the paper's."""
    example, backend = target.example, target.backend
    backend_config(backend)  # both backends ship with tvswarm: a missing one is a failure
    if backend == "casadi" and not UPDATE:
        need_golden_casadi(target.folder)
    files = render(_derivation(example), backend, target.constants)
    folder = target.folder
    if UPDATE:
        write(folder, files)
    old = committed(folder)
    diff = differences(files, old)
    assert not diff, (
        f"{folder.relative_to(ROOT)}/ differs from what the code generates now: "
        + ", ".join(diff)
        + ".  If the change is intended, rewrite the golden files with "
          "TVSWARM_UPDATE_GOLDEN=1 python -m pytest tests/test_golden.py "
          "(or python -m codegen.regenerate) and commit generated/.\n"
        + unified_diff(files, old, folder.relative_to(ROOT).as_posix())
    )


def test_tampered_file_shows_a_unified_diff(tmp_path) -> None:
    """A golden failure prints the diff of the first differing file, in the test's
    helper and in ``python -m codegen.regenerate --check``."""
    import io
    import shutil
    files = {"a.c": b"int a;\n", "b.h": b"line 1\nline 2\nline 3\n"}
    tampered = dict(files, **{"b.h": b"line 1\nline two\nline 3\n"})
    text = unified_diff(files, tampered, "gen")
    assert "--- gen/b.h (committed)" in text and "+++ gen/b.h (generated now)" in text
    assert "-line two\n" in text and "+line 2\n" in text
    assert unified_diff(files, files) == ""

    # the CLI on a copy of the repository's inputs with one golden line changed
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "examples", root / "examples")
    shutil.copytree(ROOT / "generated", root / "generated",
                    ignore=shutil.ignore_patterns("*.o", "*.a", "*.so"))
    target = root / "generated" / "paper_single" / "sympy" / "paper_single.h"
    lines = target.read_text().splitlines(keepends=True)
    k = next(j for j, ln in enumerate(lines) if ln.startswith("#define PAPER_SINGLE_N "))
    lines[k] = "#define PAPER_SINGLE_N 999 /* tampered */\n"
    target.write_text("".join(lines))
    out = io.StringIO()
    assert run(check=True, root=root, out=out) == 1
    report = out.getvalue()
    assert "generated/paper_single/sympy/paper_single.h (content differs)" in report
    assert "+++ generated/paper_single/sympy/paper_single.h (generated now)" in report
    assert "-#define PAPER_SINGLE_N 999 /* tampered */" in report
