"""Start-up (issue 28 item 5): ``import verify.cli`` and ``tvswarm --help`` load no SymPy
(checked in a fresh interpreter's sys.modules, not timed), and the static names the
parsers print are the registries'."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _loaded(code: str) -> set[str]:
    """The top-level packages a fresh interpreter holds after running ``code``."""
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))"],
                         cwd=ROOT, capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_import_verify_cli_loads_no_sympy():
    loaded = _loaded("import verify.cli")
    assert "verify" in loaded and "sympy" not in loaded and "numpy" not in loaded


def test_help_lists_every_command_without_importing_one():
    code = ("import contextlib, io\nfrom verify.cli import main\nbuf = io.StringIO()\n"
            "with contextlib.redirect_stdout(buf):\n    try:\n        main(['--help'])\n"
            "    except SystemExit:\n        pass\n"
            "from verify.cli import COMMANDS\nassert all(c in buf.getvalue() for c in COMMANDS)")
    loaded = _loaded(code)
    assert "sympy" not in loaded and "numpy" not in loaded


def test_static_names_are_the_registries():
    from codegen.emit import BACKENDS
    from symbolic.law import BLOCKS, SMOOTHINGS
    from verify.cli import options
    assert options.BACKENDS == BACKENDS
    assert options.LAW_BLOCKS == BLOCKS and options.LAW_SMOOTHINGS == SMOOTHINGS


def test_listing_help_is_each_command_parsers_help():
    from verify.cli import COMMANDS, build_parser
    full = build_parser()._subparsers._group_actions[0]
    listing = build_parser(listing=True)._subparsers._group_actions[0]
    assert set(full.choices) == set(listing.choices) == set(COMMANDS)
    helps = lambda a: {c.dest: c.help for c in a._choices_actions}
    assert helps(full) == helps(listing)


def test_symbolic_derive_stays_the_function_once_its_module_loads():
    loaded = _loaded("import symbolic\nassert 'sympy' not in __import__('sys').modules\n"
                     "import symbolic.derive\nassert callable(symbolic.derive) and "
                     "symbolic.derive.__name__ == 'derive'\n"
                     "from symbolic import derive\nassert derive is symbolic.derive")
    assert "sympy" in loaded
