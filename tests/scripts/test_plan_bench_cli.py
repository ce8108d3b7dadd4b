"""CLI smoke tests: ``relopush plan --json`` and ``relopush bench --limit 2``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.runner.plan_jobs import RECORD_FIELDS
from scripts.cli import main


def test_plan_json_has_the_record_fields(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    png = tmp_path / "plan.png"
    code = main(["plan", "--instances", "m3", "--index", "0", "--json", "--plot", str(png)])
    rec = json.loads(capsys.readouterr().out)
    assert set(RECORD_FIELDS) <= set(rec)
    assert rec["planner"] == "relopush" and rec["index"] == 0
    assert code == (0 if rec["success"] else 1)
    assert png.stat().st_size > 10_000


def test_bench_limit_two_writes_two_exact_lines(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    code = main(["bench", "--instances", "m3", "--limit", "2", "--out", str(out)])
    assert code == 0
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert sorted(r["index"] for r in lines) == [0, 1]
    for r in lines:
        assert set(RECORD_FIELDS) <= set(r)
        assert r["settings"] == {"planner": "relopush", "workspace": [4.0, 5.2],
                                 "time_budget_s": 10.0, "paper_mode": False}
        assert r["instance"]["file"] == "m3" and len(r["instance"]["sha256"]) == 64
        assert r["instance"]["path"].endswith("data_3o_2.txt")
        assert r["plan_valid"] is True and r["validation_problems"] == []
        assert r["version"] and "git_commit" in r and r["machine"]["cores"] >= 1
    text = capsys.readouterr().out
    assert "machine:" in text and "S %" in text and "m3" in text
    for column in ("med", "p95", "max", "failures"):
        assert column in text
    assert "nan" not in text


@pytest.mark.parametrize("argv", [
    ["plan", "--instances", "m3", "--index", "100"],
    ["plan", "--instances", "nope.txt", "--index", "0"],
    ["plan", "--instances", "m3", "--index", "0", "--workspace", "4by5"],
])
def test_plan_bad_input_exits_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    assert "error" in capsys.readouterr().err
