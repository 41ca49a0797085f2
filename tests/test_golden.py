"""Golden files: the committed C under generated/ must equal what the current code
generates from examples/*.toml.

To accept a deliberate change of the generated code, rewrite the golden files with

    TVSWARM_UPDATE_GOLDEN=1 python -m pytest tests/test_golden.py

(or ``python -m codegen.regenerate``) and commit generated/.
"""

from __future__ import annotations

import os

import pytest

from codegen.emit import BACKENDS, backend_generator
from codegen.regenerate import ROOT, EXAMPLES, committed, differences, render, write

UPDATE = os.environ.get("TVSWARM_UPDATE_GOLDEN") == "1"

_DERIVATIONS: dict[str, object] = {}


def _derivation(example: str):
    if example not in _DERIVATIONS:
        from symbolic.derive import derive
        from symbolic.spec import load_spec
        _DERIVATIONS[example] = derive(load_spec(ROOT / "examples" / f"{example}.toml"))
    return _DERIVATIONS[example]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_generated_matches_golden(example: str, backend: str) -> None:
    backend_generator(backend)  # both backends ship with tvswarm: a missing one is a failure
    files = render(_derivation(example), backend)
    folder = ROOT / "generated" / example / backend
    if UPDATE:
        write(folder, files)
    diff = differences(files, committed(folder))
    assert not diff, (
        f"generated/{example}/{backend}/ differs from what the code generates now: "
        + ", ".join(diff)
        + ".  If the change is intended, rewrite the golden files with "
          "TVSWARM_UPDATE_GOLDEN=1 python -m pytest tests/test_golden.py "
          "(or python -m codegen.regenerate) and commit generated/."
    )
