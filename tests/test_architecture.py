"""The house rules of docs/design.md: layers enforced by import-linter (pyproject.toml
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


#: files under the same cap besides the Python modules: the C harness (sim.c and the
#: parts it includes, sim.h, float_shim.h) and the C code generators' templates
CAPPED_C = (("verify/sim/harness", ("*.c", "*.h")), ("codegen", ("*.tmpl",)))


def capped_files(root: Path) -> list[Path]:
    """The Python modules of PACKAGES and the C sources of CAPPED_C under ``root``."""
    files = [f for pkg in PACKAGES for f in (root / pkg).rglob("*.py")]
    for folder, patterns in CAPPED_C:
        files += [f for pat in patterns for f in (root / folder).rglob(pat)]
    return sorted(files)


def over_the_cap(root: Path, limit: int = MAX_LINES) -> list[str]:
    """``path (n lines)`` of every capped file under ``root`` longer than ``limit``."""
    big = []
    for f in capped_files(root):
        n = len(f.read_text(encoding="utf-8").splitlines())
        if n > limit:
            big.append(f"{f.relative_to(root).as_posix()} ({n} lines)")
    return big


def test_no_module_over_700_lines():
    files = {f.relative_to(ROOT).as_posix() for f in capped_files(ROOT)}
    assert {"verify/sim/harness/sim.c", "verify/sim/harness/sim.h",
            "verify/sim/harness/sim_integrators.c"} <= files        # C is covered
    assert any(f.endswith(".tmpl") for f in files)
    big = over_the_cap(ROOT)
    assert not big, "split these files by concept: " + ", ".join(big)


def test_the_line_cap_can_fail(tmp_path):
    """A capped file one line over the cap is reported, Python and C alike; one at the cap
    and files outside the capped folders are not."""
    long, at_cap = "x = 1\n" * (MAX_LINES + 1), "x = 1\n" * MAX_LINES
    files = {"verify/sim/harness/sim_big.c": long, "verify/sim/harness/big.h": long,
             "codegen/c/templates/big.c.tmpl": long, "symbolic/big.py": long,
             "verify/sim/harness/sim.c": at_cap, "codegen/ok.py": at_cap,
             "generated/x/big.c": long, "bench/big.py": long}
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert over_the_cap(tmp_path) == [
        f"{rel} ({MAX_LINES + 1} lines)" for rel in sorted(
            ("codegen/c/templates/big.c.tmpl", "symbolic/big.py", "verify/sim/harness/big.h",
             "verify/sim/harness/sim_big.c"))]


# --- public APIs of dependencies only -------------------------------------------------
#
# Two patterns broke a fresh clone before and are refused here:
# * inside ``@composite`` the ``draw`` argument is Hypothesis' internal
#   ``ConjectureData.draw``: it takes the strategy and nothing else (the labelled draw is
#   ``st.data()`` then ``data.draw(strategy, label=...)``);
# * a dependency's private (``_x``) or ``internal`` module, or a private attribute of a
#   dependency module, is no API: it can move in any release.

import ast  # noqa: E402

DEPENDENCIES = frozenset({
    "sympy", "casadi", "numpy", "flint", "dask", "distributed", "matplotlib", "hypothesis",
    "mpmath", "tqdm", "pytest", "xdist", "atheris", "importlinter", "grimp"})
SCANNED = (*PACKAGES, "tests", "bench", "examples")


def _private(name: str) -> bool:
    return name == "internal" or (name.startswith("_") and not name.startswith("__"))


def _composite(fn: ast.AST) -> bool:
    for dec in getattr(fn, "decorator_list", ()):
        target = dec.func if isinstance(dec, ast.Call) else dec
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name == "composite":
            return True
    return False


def public_api_violations(source: str, filename: str = "<source>") -> list[str]:
    """Where ``source`` passes anything but the strategy to a composite's ``draw``, or
    reaches into a dependency's private or internal module or attribute."""
    tree = ast.parse(source, filename)
    found: list[str] = []
    aliases: dict[str, str] = {}             # local name -> dependency module path
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                if top in DEPENDENCIES:
                    aliases[a.asname or top] = a.name if a.asname else top
                    if any(map(_private, a.name.split("."))):
                        found.append(f"{filename}:{node.lineno}: import {a.name}")
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] in DEPENDENCIES:
                if any(map(_private, parts)):
                    found.append(f"{filename}:{node.lineno}: from {node.module} import ...")
                for a in node.names:
                    if _private(a.name):
                        found.append(f"{filename}:{node.lineno}: from {node.module} import {a.name}")
                    else:
                        aliases.setdefault(a.asname or a.name, f"{node.module}.{a.name}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in aliases and _is_module_path(aliases[base.id]):
                found.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
        if _composite(node) and node.args.args:
            draw = node.args.args[0].arg
            for call in ast.walk(node):
                if (isinstance(call, ast.Call) and isinstance(call.func, ast.Name)
                        and call.func.id == draw and (call.keywords or len(call.args) != 1)):
                    found.append(f"{filename}:{call.lineno}: {draw}() inside @composite "
                                 f"takes one strategy and nothing else: {ast.unparse(call)}")
    return found


def _is_module_path(path: str) -> bool:
    """True for the import path of a module (``numpy``, ``sympy.core.function``), false
    for a name imported from one (``hypothesis.strategies.composite`` is a module, so
    ``st`` counts; ``flint.arb`` is a class, whose ``_mpf_``-style slots we never read
    through the class name either way)."""
    import importlib.util
    try:
        return importlib.util.find_spec(path) is not None
    except (ImportError, ValueError):
        return False


def test_dependencies_are_used_through_public_apis_only():
    found = []
    for folder in SCANNED:
        for f in sorted((ROOT / folder).rglob("*.py")):
            found += public_api_violations(f.read_text(encoding="utf-8"), str(f.relative_to(ROOT)))
    assert not found, "private or internal use of a dependency:\n" + "\n".join(found)


def test_the_public_api_scan_can_fail():
    """Each pattern the scan refuses is caught, and the public spellings pass."""
    bad = {
        "labelled composite draw": (
            "from hypothesis import strategies as st\n"
            "@st.composite\ndef s(draw):\n    return draw(st.integers(), label='n')\n"),
        "bare composite decorator": (
            "from hypothesis.strategies import composite, integers\n"
            "@composite\ndef s(d):\n    return d(integers(), 'n')\n"),
        "internal module": "from hypothesis.internal.conjecture.data import ConjectureData\n",
        "private module": "import numpy._core.multiarray\n",
        "private name": "from sympy.core.numbers import _illegal\n",
        "private attribute": "import sympy as sp\nx = sp.core.numbers._illegal\n",
    }
    for what, src in bad.items():
        assert public_api_violations(src), what
    good = ("from hypothesis import strategies as st\n"
            "@st.composite\ndef s(draw):\n    return draw(st.integers())\n"
            "@st.composite\ndef t(draw):\n    return draw(s())\n"
            "def u(data):\n    return data.draw(st.integers(), label='n')\n"
            "import sympy as sp\nclass P(sp.Basic):\n    def _print_Add(self):\n        return self._x\n"
            "v = sp.__version__\n")
    assert public_api_violations(good) == []


# --- one guarded door for expensive symbolic work (symbolic/guard.py) ------------------

#: SymPy functions that may run without end or without memory bound on user input:
#: only symbolic/guard.py calls them, under a deadline and a size limit
GUARDED = frozenset({"simplify", "cancel", "expand", "factor", "together", "trigsimp",
                     "nsimplify", "factor_terms", "ratsimp", "powsimp", "radsimp", "apart",
                     "expand_mul", "expand_power_base", "expand_log", "expand_trig",
                     "expand_func", "expand_complex", "combsimp", "gammasimp", "logcombine"})
#: method names that are SymPy's only (``cancel`` is also a Future's, so it is matched
#: only as ``sp.cancel`` / ``from sympy import cancel``)
GUARDED_METHODS = GUARDED - {"cancel", "apart"}
GUARD_HOME = "symbolic/guard.py"
#: the benchmark's plain-SymPy peer is, on purpose, the script a user would write
UNGUARDED_ON_PURPOSE = frozenset({"bench/sympy_plain.py"})


def unguarded_calls(source: str, filename: str = "<source>") -> list[str]:
    """Where ``source`` calls or names an expensive SymPy function directly instead of
    through :mod:`symbolic.guard`."""
    tree = ast.parse(source, filename)
    found: list[str] = []
    sympy_names = set()
    guard_names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "sympy" or a.name.startswith("sympy."):
                    sympy_names.add(a.asname or "sympy")
                if a.name == "symbolic.guard":
                    guard_names.add(a.asname or "symbolic")
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.module == "sympy" or node.module.startswith("sympy."):
                for a in node.names:
                    if a.name in GUARDED:
                        found.append(f"{filename}:{node.lineno}: from {node.module} import {a.name}")
            if node.module.endswith("guard") or any(a.name == "guard" for a in node.names):
                guard_names.update(a.asname or a.name for a in node.names)
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute) or node.attr not in GUARDED:
            continue
        base = node.value
        root = base
        while isinstance(root, ast.Attribute):
            root = root.value
        if isinstance(root, ast.Name) and root.id in guard_names:
            continue                                     # guard.simplify(...): the door
        if isinstance(root, ast.Name) and root.id in sympy_names:
            found.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
        elif node.attr in GUARDED_METHODS:
            found.append(f"{filename}:{node.lineno}: .{node.attr}(...) method")
    return found


def test_expensive_sympy_goes_through_the_guard():
    found = []
    for pkg in (*PACKAGES, "bench"):
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel == GUARD_HOME or rel in UNGUARDED_ON_PURPOSE:
                continue
            found += unguarded_calls(f.read_text(encoding="utf-8"), rel)
    assert not found, ("call these through symbolic.guard (a deadline and a size limit):\n"
                       + "\n".join(found))


def test_the_guard_scan_can_fail():
    bad = ["import sympy as sp\ny = sp.simplify(x)\n",
           "import sympy\ny = sympy.expand(x)\n",
           "from sympy import factor\n",
           "import sympy as sp\nM = A.applyfunc(sp.cancel)\n",
           "y = (x + 1).expand()\n",
           "import sympy as sp\ny = sp.polys.polytools.together(x)\n"]
    for src in bad:
        assert unguarded_calls(src), src
    good = ("import sympy as sp\nfrom symbolic import guard\n"
            "y = guard.simplify(x, fallback=x)\nz = guard.expand(x)\nfut.cancel()\n"
            "from symbolic.guard import simplify\n")
    assert unguarded_calls(good) == []


# ---------------------------------------------------------------------------
# laws: consumers read the LawProgram, never a block's name (issue 25 item 2)
# ---------------------------------------------------------------------------

#: where a block's name may decide something: the blocks themselves, and the NumPy
#: reference, the hand-written oracle the differential tests compare against
LAW_NAME_HOMES = ("symbolic/law/", "verify/sim/reference_law.py", "verify/sim/reference.py")


def law_name_branches(source: str, filename: str = "<source>") -> list[str]:
    """Where ``source`` reads a law's block by name to decide something: an attribute
    ``placement`` / ``adaptive`` / ``weighted`` of an object named ``law`` (``law.x``,
    ``p.law.x``), or a comparison with a block name."""
    from symbolic.law import BLOCKS
    tree = ast.parse(source, filename)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr in ("placement", "adaptive", "weighted"):
            base = node.value
            name = base.attr if isinstance(base, ast.Attribute) else getattr(base, "id", "")
            if name == "law":
                found.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.Compare):
            for c in (node.left, *node.comparators):
                if isinstance(c, ast.Constant) and isinstance(c.value, str) and c.value in BLOCKS:
                    found.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_consumer_branches_on_a_law_block_name():
    found = []
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel.startswith(LAW_NAME_HOMES):
                continue
            found += law_name_branches(f.read_text(encoding="utf-8"), rel)
    assert not found, "read the LawProgram (law.program(dynamics)) instead:\n  " + \
        "\n  ".join(found)


def test_the_law_name_scan_can_fail():
    src = ("def f(problem, law):\n"
           "    if problem.law.placement == 'pairwise':\n"
           "        return 1\n"
           "    return law.adaptive\n")
    found = law_name_branches(src, "x.py")
    assert len(found) == 3 and all(f.startswith("x.py:") for f in found)
    assert law_name_branches("def f(law):\n    return law.program('single').weighted\n") == []
