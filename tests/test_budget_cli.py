"""Every command takes --budget (docs/reference/budgets.md): past it
the unfinished checks are "not established (budget)", the main output is produced, and
a bad value exits 2 naming --budget."""

from __future__ import annotations

import json

import pytest

from verify.cli import main

from test_budget_symbolic import SOFTPLUS

COMMANDS = ("derive", "simulate", "check", "compare", "fuzz", "paper")


@pytest.fixture(scope="module")
def softplus(tmp_path_factory):
    p = tmp_path_factory.mktemp("budget") / "softplus.toml"
    p.write_text(SOFTPLUS)
    return p


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_documents_its_budget(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--budget SECONDS" in out and "not established (budget)" in " ".join(out.split())


@pytest.mark.parametrize("command", ("derive", "simulate", "check", "compare", "fuzz"))
def test_a_bad_budget_exits_2_naming_it(command, softplus, tmp_path, capsys):
    extra = {"simulate": ["--out", str(tmp_path / "o")], "compare": ["--laws", "paper",
                                                                     "--out", str(tmp_path / "c")]}
    code = main([command, str(softplus), *extra.get(command, []), "--budget", "nan"])
    assert code == 2
    assert "--budget" in capsys.readouterr().err


def test_derive_past_its_budget_prints_every_term_and_says_budget(softplus, capsys):
    from symbolic import check_cache
    check_cache.clear_memory()
    assert main(["derive", str(softplus), "--budget", "0.001", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["agents"]) == 6                           # every agent's terms printed
    cut = [v for v in doc["assumptions"]["verdicts"] if "budget" in v["detail"]]
    assert cut, "the verdicts the budget cut short say so"
    assert all(v["holds"] is not True for v in cut)          # none is claimed to hold
    check_cache.clear_memory()
    assert main(["derive", str(softplus), "--format", "json"]) == 0   # not kept as the answer
    full = json.loads(capsys.readouterr().out)["assumptions"]["verdicts"]
    assert [v for v in full if v["label"] == "as1" and v["holds"] is True]


def test_simulate_past_its_budget_still_runs(softplus, tmp_path, capsys):
    from symbolic import check_cache
    check_cache.clear_memory()
    out = tmp_path / "sim"
    code = main(["simulate", str(softplus), "--out", str(out), "--t-end", "0.05",
                 "--budget", "0.001"])
    assert code == 0, capsys.readouterr().err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    check_cache.clear_memory()
