"""Fixtures of the test suite: toolchains, CasADi golden files, the order of the test
files.  The Hypothesis profiles and the private assumption cache are set in the
repository's conftest.py (they hold for the examples of README.md and docs/ too)."""

import os

# --- toolchains (issue 13 item 4): one rule for every test that needs a cross compiler
import pytest  # noqa: E402


def in_ci() -> bool:
    """True under CI (.ci/run exports CI=true)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require_toolchain(target) -> None:
    """Return when ``target``'s programs (a codegen.toolchain.Target) are installed.  Else
    fail under CI, which installs them (.ci/run), and skip with the reason elsewhere: a
    missing toolchain is never a silent pass in CI."""
    miss = target.missing()
    if not miss:
        return
    msg = (f"{target.name}: {', '.join(miss)} not installed"
           + (f" (Debian: apt-get install {target.package})" if target.package else ""))
    if in_ci():
        pytest.fail(f"{msg}; CI must have it (.ci/run installs it)", pytrace=False)
    pytest.skip(msg)


@pytest.fixture
def need_toolchain():
    """``need_toolchain(target)``: :func:`require_toolchain` as a fixture."""
    return require_toolchain


# --- CI wall time: the longest test files first --------------------------------------
#: Test files in decreasing order of measured run time (`pytest --durations=0`, summed
#: per file, session 4).  `make test` runs pytest-xdist with ``--dist loadfile``, which
#: hands files to workers in collection order; a long file collected last (alphabetical
#: order) ran alone at the end while the other worker idled.  Longest first bounds that
#: tail.  Only the order changes: files not listed keep their order after these.
LONGEST_FIRST = (
    "test_differential.py", "test_scalar_float.py", "test_soundness.py",
    "test_law_reference.py", "test_sweep_cluster.py", "test_proofs.py",
    "test_sanitizers.py", "test_properties.py", "test_first_hour.py", "test_pipeline.py",
    "test_codegen_sympy.py", "test_structure.py", "test_sweep.py", "test_harness.py",
    "test_atomic.py",
    # the pages whose examples take longest (the repository's conftest.py runs them)
    "first-hour.md", "compare-laws.md", "single-precision.md", "own-cost.md",
)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable


# --- golden files of the CasADi backend ------------------------------------------------
import re  # noqa: E402

_CASADI_STAMP = re.compile(rb"CasADi backend, CasADi ([0-9][0-9A-Za-z.+-]*)\)")


def golden_casadi_mismatch(folder) -> str | None:
    """None when the CasADi that wrote the committed C in ``folder`` (its header says
    which) is the installed one, else a message naming both versions."""
    import casadi
    from pathlib import Path
    stamps = {m.group(1).decode() for f in sorted(Path(folder).rglob("*.c"))
              for m in [_CASADI_STAMP.search(f.read_bytes())] if m}
    if not stamps or stamps == {casadi.__version__}:
        return None
    return (f"{folder}: golden C written by CasADi {', '.join(sorted(stamps))}, "
            f"CasADi {casadi.__version__} installed (requirements/test.lock pins the former)")


def require_golden_casadi(folder) -> None:
    """Return when the committed CasADi-backend C in ``folder`` was written by the
    installed CasADi.  CasADi's generated C differs between its releases, so the golden
    bytes hold for the locked version only: another version (``make test-oldest``)
    skips with both versions named, and under CI, which installs the lock, a mismatch
    fails."""
    msg = golden_casadi_mismatch(folder)
    if msg is None:
        return
    if in_ci():
        pytest.fail(msg, pytrace=False)
    pytest.skip(msg)


@pytest.fixture
def need_golden_casadi():
    """``need_golden_casadi(folder)``: :func:`require_golden_casadi` as a fixture."""
    return require_golden_casadi
