"""``relopush env-bench`` prints the machine and one line per measured case."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scripts.cli import main


def test_env_bench_prints_and_writes_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    out = tmp_path / "bench.json"
    rc = main(["env-bench", "--steps", "20", "--frames", "3", "--repeats", "1",
               "--ids", "ReloPush-m2-v0", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0
    assert text.startswith("machine: ") and "cores" in text
    assert "ReloPush-m2-v0 steps/s" in text and "CartPole-v1 steps/s" in text
    data = json.loads(out.read_text())
    assert data["machine"]["cores"] >= 1
    assert {r["name"] for r in data["rates"]} >= {"ReloPush-m2-v0 steps/s"}
