"""CLI smoke tests: ``relopush plan --json`` and ``relopush bench --limit 2``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planners.benchmark import RECORD_FIELDS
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
    assert [r["index"] for r in lines] == [0, 1]
    assert all(tuple(r) == RECORD_FIELDS for r in lines)
    text = capsys.readouterr().out
    assert "machine:" in text and "S %" in text and "m3" in text


@pytest.mark.parametrize("argv", [
    ["plan", "--instances", "m3", "--index", "100"],
    ["plan", "--instances", "nope.txt", "--index", "0"],
    ["plan", "--instances", "m3", "--index", "0", "--workspace", "4by5"],
])
def test_plan_bad_input_exits_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert "error" in capsys.readouterr().err
