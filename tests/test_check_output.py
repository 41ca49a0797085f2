"""Issue 14, item 8: readable `tvswarm check` text.  One table line per claim, long
evidence and counterexamples in numbered notes below the table, shortened by default with a
note saying so, `--verbose` in full; the certificate's progress bar only on a terminal.

Lean: a stand-in report built from real Claim objects (the proofs take ~20 s)."""

from __future__ import annotations

import io
import json
from pathlib import Path
from types import SimpleNamespace

from verify.cli import main
from verify.theory.check_report import CheckReport, certify_bar
from verify.theory.proofs.claims import Claim, Counterexample
from verify.theory.proofs.status import propagate

SINGLE = Path(__file__).resolve().parents[1] / "examples/paper_single.toml"
T2 = "theoremswarmdouble"
#: a multi-line matrix of ~5 kB, as SymPy prints large counterexamples
BIG = "\n".join(f"[{', '.join(f'{k * 40 + j}.123456789' for j in range(10))}]" for k in range(40))
MATRIX = "Matrix([\n[1, 2],\n[3, 4]])"


def _claim(cid, step, verdict, evidence="ok", claim="a step", down=(), ce=None):
    return Claim(T2, step, claim, (), verdict, evidence, None, tuple(down), id=cid,
                 counterexample=ce)


def fake_report() -> CheckReport:
    ce = Counterexample("double.W1_total", (), 6, 2, (("t", "9/4"),), "==", BIG, "0",
                        source="spec fake")
    claims = [_claim("T2.H.solutions", "solutions", "assumed"),
              _claim("T2.W1.total", "W1dot", "refuted", "see counterexample", ce=ce,
                     down=("T2.sums",)),
              _claim("T2.sums", "sums", "proved", "reduced: " + MATRIX, down=("T2.xvbound",)),
              _claim("T2.xvbound", "xvbound", "proved",
                     claim="the centre tracks x*(t) " + "and so on " * 20)]
    claims += [_claim(f"T2.k{k}", f"step k{k}", "not established", "budget",
                      down=("T2.xvbound",)) for k in range(12)]
    return CheckReport(SimpleNamespace(name="fake", dynamics="double"), propagate(claims),
                       None, SimpleNamespace(to_text=lambda: "assumptions: stand-in",
                                             to_dict=lambda: {}))


def _table(text: str) -> list[str]:
    lines = text.splitlines()
    start = next(k for k, ln in enumerate(lines) if ln.startswith("-----"))
    end = lines.index("", start)
    return lines[start + 1:end]


def test_table_one_line_per_claim_long_evidence_in_notes():
    rep = fake_report()
    text = rep.to_text()
    rows = _table(text)
    assert len(rows) == len(rep.claims)
    assert all(r.startswith(T2) for r in rows)
    for r in rows:                      # a cut cell always points to its note
        if "…" in r:
            assert "[" in r and "]" in r
    assert "notes (referenced as [n] in the evidence column):" in text
    assert "counterexample: N=6, m=2, t=9/4" in text
    # shortened by default, and it says how to see it in full
    flat = " ".join(text.split())
    assert BIG not in text and "more characters; `tvswarm check --verbose` prints it" in flat
    assert len(text) < 5000
    assert "`tvswarm check --verbose` prints them in full" in flat
    # the conclusion's chain is summarised, not 16 entries on one line
    concl = text[:text.index("\n\n", text.index("Theorem"))]
    assert max(len(ln) for ln in concl.splitlines()) <= 112
    assert "+" in concl and "more" in concl


def test_verbose_prints_counterexamples_and_chains_in_full():
    rep = fake_report()
    text = rep.to_text(verbose=True)
    for line in BIG.splitlines():
        assert line in text                     # no wrapping, no cut
    assert "chain: " + "T2.sums [" in text or "T2.k11 [" in text
    assert "shortened:" not in text
    assert len(_table(text)) == len(rep.claims)


def test_cli_verbose_flag_and_json_unchanged(capsys, monkeypatch):
    import verify.cli.check as chk
    monkeypatch.setattr(chk, "run_check", lambda *a, **k: fake_report())
    main(["check", str(SINGLE), "--no-simulate", "--report-only"])
    short = capsys.readouterr().out
    main(["check", str(SINGLE), "--no-simulate", "--report-only", "--verbose"])
    full = capsys.readouterr().out
    assert BIG.splitlines()[-1] in full and BIG.splitlines()[-1] not in short
    main(["check", str(SINGLE), "--no-simulate", "--report-only", "--json"])
    doc = json.loads(capsys.readouterr().out)
    ce = next(c for c in doc["claims"] if c["id"] == "T2.W1.total")["counterexample"]
    assert ce["lhs"] == BIG


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_certificate_progress_bar_only_on_a_terminal():
    assert certify_bar(io.StringIO()) is None
    out = _Tty()
    bar = certify_bar(out)
    bar.update_to(1, 4)
    bar.update_to(4, 4)
    bar.close()
    assert "4/4" in out.getvalue() and "certifying" in out.getvalue()


def test_certificate_reports_progress():
    from symbolic.assumptions import check_assumptions
    from symbolic.derive import derive
    from symbolic.spec import load_spec
    from verify.theory.gains import gain_report
    der = derive(load_spec(Path(__file__).resolve().parents[1] / "examples/paper_double.toml"))
    calls = []
    gain_report(der, check_assumptions(der), progress=lambda d, n: calls.append((d, n)))
    assert calls and calls[-1] == (12, 12) and [d for d, _ in calls] == list(range(1, 13))
