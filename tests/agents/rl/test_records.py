"""Kept run records (docs/records/<run>/) rebuild the page without the run directories."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from agents.rl.records import progress_rows
from scripts.cli import main

HERE = Path(__file__).parent
TINY = ["--config", str(HERE / "tiny.yml"), "--eval-freq", "64", "--eval-episodes", "1",
        "--checkpoint-freq", "64", "--no-progress"]


def test_kept_records_regenerate_the_page_with_sections_by_origin(tmp_path) -> None:
    run = tmp_path / "runs" / "ppo_s0"
    assert main(["train", "--algo", "ppo", "--env", "ReloPush-Random-v0", "--timesteps", "128",
                 "--seed", "0", "--out", str(run), *TINY]) == 0
    assert main(["eval", "--policy", f"ppo:{run / 'model.zip'}", "--env", "ReloPush-Random-v0",
                 "--episodes", "2", "--seed", "100000", "--out", str(run / "eval.jsonl")]) == 0
    rec = json.loads((run / "eval.jsonl").read_text().splitlines()[0])
    expert = tmp_path / "runs" / "expert.jsonl"
    expert.write_text(json.dumps(rec | {"policy": "expert", "success": True}) + "\n")
    page, records = tmp_path / "docs" / "results.md", tmp_path / "docs" / "records"
    assert main(["compare", str(run), str(expert), "--out", str(page),
                 "--keep-records", str(records)]) == 0
    kept = records / "ppo_s0"
    assert sorted(p.name for p in kept.iterdir()) == [
        "eval.jsonl", "learning.jsonl", "model.json", "progress.csv", "run.json", "state.json"]
    first = page.read_text()
    assert f"relopush compare {kept} {records / 'expert.jsonl'}" in first
    assert first.index("### Expert and baselines") < first.index("### RL from scratch")
    shutil.rmtree(tmp_path / "runs")  # the page comes back from the kept records alone
    assert main(["compare", str(kept), str(records / "expert.jsonl"), "--out", str(page)]) == 0
    def same(text: str) -> list[str]:  # the machine line carries the current load average
        return [x for x in text.splitlines() if not x.startswith("Machine:")]
    assert same(page.read_text()) == same(first)
    lines = (kept / "progress.csv").read_text().splitlines()
    assert lines[0] == "episode,env_steps,wall_s,return,length,success" and len(lines) > 1


def test_progress_rows_put_sessions_in_order(tmp_path) -> None:
    for folder, t in (("monitor", 5.0), ("monitor/stage1", 1.0), ("monitor/stage0", 2.0)):
        d = tmp_path / folder
        d.mkdir(parents=True, exist_ok=True)
        (d / "0.monitor.csv").write_text('#{"t_start": 0}\nr,l,t,is_success\n'
                                         f"1.0,10,{t},True\n")
    rows = progress_rows(tmp_path)
    assert [r[0] for r in rows] == [5.0, 7.0, 8.0]  # monitor/, stage0, stage1
