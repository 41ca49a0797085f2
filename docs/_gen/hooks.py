"""MkDocs hooks of the tvswarm docs (mkdocs.yml ``hooks:``).

A page marks each generated part with one line ``<!-- gen: NAME [ARGUMENT] -->``; at build
time the line is replaced by :func:`generate.render` ``(NAME, ARGUMENT)``, made from the
code itself (the argparse parsers, the spec tables of symbolic/schema.py, a golden header
of generated/, the claims lists of verify/theory, the exit-code table), so a reference
page cannot drift from the code.  An unknown NAME stops the build."""

from __future__ import annotations

import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
MARK = re.compile(r"^<!-- gen: ([a-z-]+)(?: (\S+))? -->$", re.M)


def on_config(config):
    for path in (str(ROOT), str(HERE)):
        if path not in sys.path:
            sys.path.insert(0, path)
    return config


def on_page_markdown(markdown, page, config, files):
    import generate
    return MARK.sub(lambda m: generate.render(m.group(1), m.group(2)), markdown)
