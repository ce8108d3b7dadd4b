"""Smoke tests of ``relopush run`` and ``relopush eval`` (real env, planner and expert)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.evaluation import REQUIRED_FIELDS
from scripts.cli import main


def test_run_prints_metrics_and_writes_plot_and_video(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    plot, video = tmp_path / "m3.png", tmp_path / "m3.mp4"
    rc = main(["run", "--env", "ReloPush-m3-v0", "--seed", "0", "--plot", str(plot),
               "--video", str(video), "--speedup", "20"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "success" in out and "real-time factor" in out and "machine:" in out
    assert plot.stat().st_size > 10_000 and video.stat().st_size > 10_000
    assert not list(tmp_path.glob("*.part*"))


def test_run_json_on_a_paper_instance(capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["run", "--env", "ReloPush-m3-v0", "--instances", "m3", "--index", "4", "--json"])
    row = json.loads(capsys.readouterr().out.splitlines()[0])
    assert rc == 0 and row["success"] is True
    assert set(REQUIRED_FIELDS) <= set(row)


def test_run_rejects_a_bad_index(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--env", "ReloPush-m3-v0", "--instances", "m3", "--index", "500"]) == 2
    assert "--index 500 outside 0..99" in capsys.readouterr().err


def test_eval_writes_one_line_per_episode_and_a_table(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    out_file = tmp_path / "res.jsonl"
    rc = main(["eval", "--policy", "expert", "--env", "ReloPush-m3-v0", "--instances", "m3",
               "--episodes", "2", "--out", str(out_file)])
    out = capsys.readouterr().out
    assert rc == 0
    rows = [json.loads(line) for line in out_file.read_text().splitlines()]
    assert [r["episode"] for r in rows] == [0, 1]
    for r in rows:
        assert list(r)[: len(REQUIRED_FIELDS)] == list(REQUIRED_FIELDS)
        assert isinstance(r["success"], bool) and isinstance(r["n_replans"], int)
    assert "N_loss" in out and "T_e (s)" in out and "execution success" in out
    assert "median/p95/max" in out and "failures" in out and "nan" not in out
    assert not (tmp_path / "res.jsonl.part").exists()
    for r in rows:
        assert r["env_id"] == "ReloPush-m3-v0" and r["planner"] == "relopush"
        assert r["policy"] == "expert"
        assert r["instance"]["file"] == "m3" and r["instance"]["index"] == r["episode"]
        assert r["seed"] == r["episode"] and r["failure_reason"] is None
        assert r["settings"]["expert"]["time_budget_s"] == 10.0
        assert r["version"] and "git_commit" in r and "cpu" in r["machine"]
    assert main(["eval", "--instances", "m3", "--episodes", "3", "--out", str(out_file),
                 "--resume"]) == 0
    assert "(2 resumed)" in capsys.readouterr().out
    assert len(out_file.read_text().splitlines()) == 3


def test_eval_passes_env_kwargs(tmp_path: Path) -> None:
    out_file = tmp_path / "rr.jsonl"
    rc = main(["eval", "--env", "ReloPush-m3-v0", "--instances", "m3", "--episodes", "1",
               "--env-kwargs", '{"randomization": "real_robot"}', "--out", str(out_file)])
    assert rc == 0 and len(out_file.read_text().splitlines()) == 1


@pytest.mark.parametrize(("text", "match"), [('{"randomization": "nope"}', "randomization"),
                                             ("[1, 2]", "JSON object"), ("{bad", "not JSON")])
def test_eval_rejects_bad_env_kwargs(tmp_path: Path, text: str, match: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.jsonl"
    try:
        rc = main(["eval", "--env", "ReloPush-m3-v0", "--env-kwargs", text, "--out", str(out)])
    except SystemExit as e:  # argparse's own type errors
        rc = e.code
    assert rc == 2 and match in capsys.readouterr().err and not out.exists()


def test_eval_disturb_nudge_records_the_nudges(tmp_path: Path) -> None:
    out_file = tmp_path / "nudge.jsonl"
    rc = main(["eval", "--env", "ReloPush-m3-v0", "--instances", "m3", "--episodes", "1",
               "--disturb", "nudge:0.03-0.05:8-12", "--out", str(out_file)])
    row = json.loads(out_file.read_text().splitlines()[0])
    assert rc == 0 and row["disturbed"] and row["n_nudges"] >= 3
    assert row["settings"]["nudge"]["distance"] == [0.03, 0.05]
    assert row["settings"]["nudge"]["interval"] == [8.0, 12.0]


@pytest.mark.parametrize("text", ["nudge:0.05", "shove", "nudge:1-2:3-4:5-6:7-8", "knock:1"])
def test_eval_rejects_a_bad_disturb(tmp_path: Path, text: str) -> None:
    with pytest.raises(SystemExit):
        main(["eval", "--env", "ReloPush-m3-v0", "--episodes", "1", "--disturb", text,
              "--out", str(tmp_path / "x.jsonl")])
