"""pytest at the repository's root: settings shared by the test suite (tests/) and the
examples of the documentation (README.md, docs/), which run as tests (Sybil).

* Hypothesis profiles: ``ci`` (deterministic, bounded; loaded when CI is set), ``dev`` and
  ``explore`` (many examples; ``pytest --hypothesis-profile explore``).
* The assumption-check cache (symbolic.check_cache): tests and examples neither read nor
  fill the user's; each run gets its own.
* The examples run in a scratch directory of the page, where ``examples/`` and
  ``generated/`` are the repository's: a `````python`` block is a doctest when it holds
  ``>>>`` (else it is run as code); a `````console`` block is a terminal session: each
  ``$ COMMAND`` line runs (a ``tvswarm`` command in this process, anything else — a
  pipeline too — in bash), and the lines after it are its expected output (doctest
  rules: ``...`` matches anything, runs of whitespace are equal).  A ``tvswarm`` command's output is its stdout and its
  ``tvswarm: ...`` stderr lines (errors, warnings; not the progress lines); a shell
  command's is its stdout and stderr.  A changed output fails the test.  An example that
  needs a cross toolchain says so (``<!-- skip: next if(missing("cortex-m4f"), ...) -->``):
  skipped with the reason where it is missing, never under CI.
"""

import atexit
import contextlib
import doctest
import io
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, settings
from sybil import Sybil
from sybil.parsers.markdown import CodeBlockParser, PythonCodeBlockParser, SkipParser

ROOT = Path(__file__).resolve().parent

settings.register_profile(
    "ci", derandomize=True, max_examples=25, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=1000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("TVSWARM_HYPOTHESIS", "dev"))

if "TVSWARM_CACHE" not in os.environ:
    os.environ["TVSWARM_CACHE"] = tempfile.mkdtemp(prefix="tvswarm-test-cache-")
    # removed by the process that made it (xdist workers inherit the variable)
    atexit.register(shutil.rmtree, os.environ["TVSWARM_CACHE"], ignore_errors=True)

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: words that make a command a shell command (run in bash, ``tvswarm`` from the venv)
_SHELL = {"|", ">", ">>", "<", "&&", "||", ";"}


def _sessions(source: str):
    """(command, expected output) for each ``$ `` line of a console block."""
    out, cmd, want = [], None, []
    lines = source.splitlines()
    k = 0
    while k < len(lines):
        line = lines[k]
        if line.startswith("$ "):
            if cmd is not None:
                out.append((cmd, "\n".join(want).strip() + "\n"))
            cmd, want = line[2:], []
            while cmd.endswith("\\") and k + 1 < len(lines):
                k += 1
                cmd = cmd[:-1] + " " + lines[k].strip()
        elif cmd is not None:
            want.append(line)
        k += 1
    if cmd is not None:
        out.append((cmd, "\n".join(want).strip() + "\n"))
    return out


def _tvswarm(argv: list[str], cwd: Path) -> str:
    from verify.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(argv)
        except SystemExit:              # argparse: --help, or a usage error (on stderr)
            pass
    shown = [line for line in err.getvalue().splitlines() if line.startswith("tvswarm: ")]
    return out.getvalue() + "".join(f"{line}\n" for line in shown)


def _shell(command: str, cwd: Path) -> str:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    run = subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=300)
    return run.stdout + run.stderr


def evaluate_console(example):
    """Run each command of a console block; the first output that differs fails."""
    cwd = example.namespace["scratch"]
    checker = doctest.OutputChecker()
    for command, want in _sessions(example.parsed):
        words = shlex.split(command)
        alone = words and words[0] == "tvswarm" and not set(words) & _SHELL
        got = _tvswarm(words[1:], cwd) if alone else _shell(command, cwd)
        if not checker.check_output(want, got, FLAGS):
            return f"$ {command}\n" + checker.output_difference(
                doctest.Example(command, want), got, FLAGS)
    return None


def _missing(target: str) -> str:
    """For ``<!-- skip: next if(missing("cortex-m4f"), reason=...) -->``: why the cross
    toolchain of ``target`` (codegen.toolchain.TARGETS) is not usable here, "" when it
    is.  Under CI (CI set; .ci/run installs every toolchain) always "": the example runs
    and fails without it, as tests/conftest.py's require_toolchain does."""
    from codegen.toolchain import TARGETS
    if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
        return ""
    t = TARGETS[target]
    miss = t.missing()
    return f"{target}: {', '.join(miss)} not installed (Debian: {t.package})" if miss else ""


def _setup(namespace):
    """A page's examples run in its scratch folder (python blocks too: they read the
    files its console blocks wrote); the working directory is restored after the page."""
    scratch = Path(tempfile.mkdtemp(prefix="tvswarm-docs-"))
    for name in ("examples", "generated"):
        (scratch / name).symlink_to(ROOT / name)
    namespace["scratch"] = scratch
    namespace["missing"] = _missing
    namespace["cwd"] = os.getcwd()
    os.chdir(scratch)


def _teardown(namespace):
    os.chdir(namespace["cwd"])
    shutil.rmtree(namespace["scratch"], ignore_errors=True)


pytest_collect_file = Sybil(
    parsers=[PythonCodeBlockParser(doctest_optionflags=FLAGS),
             CodeBlockParser("console", evaluate_console), SkipParser()],
    patterns=["README.md", "docs/*.md", "docs/*/*.md"],
    setup=_setup, teardown=_teardown,
).pytest()
