"""The command line: formats, exit codes, one-line errors."""

import json
import math
from pathlib import Path

import pytest

from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
SINGLE = str(ROOT / "examples/paper_single.toml")
DOUBLE = str(ROOT / "examples/paper_double.toml")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("fmt", ["text", "latex", "json"])
def test_derive_formats(capsys, fmt):
    code, out, _ = run(capsys, "derive", DOUBLE, "--format", fmt)
    assert code == 0
    if fmt == "json":
        doc = json.loads(out)
        assert len(doc["agents"]) == 6 and "phi_double" in doc["agents"][0]
        assert doc["assumptions"]["applies"]["theoremswarmdouble"]["applies"] is True
        assert doc["assumptions"]["sigma"] == "2"
    elif fmt == "latex":
        assert r"\phi_i" in out and r"\begin{align*}" in out
    else:
        assert "agent 6:" in out and "Theorem theoremswarmdouble" in out


def test_eval_json_matches_hand_values(capsys):
    t, rx, ry = 1.5, 0.2, -1.0
    code, out, _ = run(capsys, "eval", SINGLE, "--agent", "3", "--t", str(t),
                       "--x", f"{rx},{ry}", "--json")
    assert code == 0
    doc = json.loads(out)
    s, c = math.sin(0.2 * t), math.cos(0.2 * t)
    assert doc["grad"] == pytest.approx([2 * (rx - 3 * s), 2 * (ry - 3 * c)], rel=1e-14)
    assert doc["hessian"] == [[2.0, 0.0], [0.0, 2.0]]
    assert doc["grad_t"] == pytest.approx([-1.2 * c, 1.2 * s], rel=1e-14)
    assert doc["phi_single"] == pytest.approx([-(rx - 3 * s) + 0.6 * c, -(ry - 3 * c) - 0.6 * s],
                                              rel=1e-14)
    assert set(doc) == {"grad", "hessian", "grad_t", "phi_single", "phi_double", "S",
                        "casadi_max_rel_diff"}
    assert 0 <= doc["casadi_max_rel_diff"] <= 1e-10


@pytest.mark.parametrize("argv, fragment", [
    (["eval", SINGLE, "--agent", "9", "--t", "0", "--x", "0,0"], "--agent"),
    (["eval", SINGLE, "--agent", "1", "--t", "0", "--x", "0"], "--x"),
    (["eval", SINGLE, "--agent", "1", "--t", "0", "--x", "a,b"], "--x"),
    (["eval", SINGLE, "--agent", "1", "--t", "0", "--x", "0,0", "--v", "1"], "--v"),
    (["eval", SINGLE, "--agent", "1", "--t", "nan", "--x", "0,0"], "t:"),
    (["derive", "/nonexistent.toml"], "not found"),
])
def test_bad_input_exit_2_one_line(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_spec_names_token(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(SINGLE).read_text().replace('cost = "', 'cost = "z + '))
    code, _, err = run(capsys, "derive", str(bad))
    assert code == 2 and "cost: unknown name 'z' at column 1" in err


def test_help_on_every_command(capsys):
    for cmd in ("derive", "eval", "simulate", "paper"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        assert "usage" in capsys.readouterr().out
