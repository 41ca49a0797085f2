"""The house rules of DESIGN.md: layers enforced by import-linter (pyproject.toml
[tool.importlinter]), modules small enough to hold one concept."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("symbolic", "codegen", "verify")
MAX_LINES = 700


def _lint_imports(root: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("lint-imports")
    assert exe.exists(), f"import-linter is a test dependency; {exe} is missing"
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run([str(exe), "--config", str(root / "pyproject.toml"), "--no-cache"],
                          cwd=root, env=env, capture_output=True, text=True, timeout=300)


def test_import_contracts_are_kept():
    r = _lint_imports(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout


def test_an_upward_import_breaks_the_contracts(tmp_path):
    """The contracts can fail: a function-local import of the command line from the
    lowest layer is reported as broken."""
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    leaf = tmp_path / "symbolic" / "geometry.py"
    leaf.write_text(leaf.read_text() + "\n\ndef _upward():\n    from verify.cli import main\n    return main\n")
    r = _lint_imports(tmp_path)
    assert r.returncode != 0
    assert "BROKEN" in r.stdout and "symbolic.geometry -> verify.cli" in r.stdout, r.stdout


def test_no_module_over_700_lines():
    big = []
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            n = len(f.read_text(encoding="utf-8").splitlines())
            if n > MAX_LINES:
                big.append(f"{f.relative_to(ROOT)} ({n} lines)")
    assert not big, "split these modules by concept: " + ", ".join(big)
