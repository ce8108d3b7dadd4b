"""Training sweeps through a stand-in trainer; summaries; progress lines on a pipe."""

from __future__ import annotations

import io
import sys
import types
from pathlib import Path
from typing import Any

import pytest

from agents.runner import TaskUnavailable, run_jobs
from agents.runner.summary import Stat, summarize
from agents.runner.sweep import check_trainer, sweep_jobs
from scripts.cli.progress import Progress


@pytest.fixture
def fake_trainer(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, Any]]:
    calls: list[dict[str, Any]] = []

    def train(env_id: str, learning_rate: float, timesteps: int, seed: int,
              out_dir: str) -> dict[str, Any]:
        calls.append({"lr": learning_rate, "seed": seed, "out_dir": out_dir})
        (Path(out_dir) / "model.zip").write_text("weights")
        return {"mean_reward": learning_rate * 1000 + seed, "timesteps": timesteps}

    module = types.ModuleType("agents.rl.train")
    module.train = train  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "agents.rl", types.ModuleType("agents.rl"))
    monkeypatch.setitem(sys.modules, "agents.rl.train", module)
    return calls


def test_sweep_runs_each_point_and_seed_once_and_resumes(
        tmp_path: Path, fake_trainer: list[dict[str, Any]]) -> None:
    jobs = sweep_jobs({"learning_rate": [1e-3, 3e-4]}, seeds=[0, 1],
                      base={"env_id": "ReloPush-m3-v0", "timesteps": 1000},
                      out_root=tmp_path / "trials")
    check_trainer(jobs[0].settings)
    out = tmp_path / "sweep.jsonl"
    s = run_jobs(jobs[:3], out)
    assert [(c["lr"], c["seed"]) for c in fake_trainer] == [(1e-3, 0), (1e-3, 1), (3e-4, 0)]
    assert all(r["success"] and r["timesteps"] == 1000 for r in s.records)
    assert Path(s.records[0]["out_dir"], "model.zip").is_file()
    s = run_jobs(jobs, out, resume=True)
    assert (s.n_resumed, s.n_ran, len(fake_trainer)) == (3, 1, 4)
    assert s.records[3]["mean_reward"] == pytest.approx(0.3 + 1)


def test_sweep_refuses_settings_the_trainer_does_not_take(
        fake_trainer: list[dict[str, Any]]) -> None:
    with pytest.raises(ValueError, match=r"no argument\(s\) \['gamma'\]"):
        check_trainer({"gamma": 0.9, "env_id": "x"})


def test_sweep_without_a_trainer_says_what_is_missing(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "agents.rl.train", None)
    with pytest.raises(TaskUnavailable, match=r"agents\.rl\.train\.train\(\)"):
        check_trainer({})
    with pytest.raises(TaskUnavailable):
        run_jobs(sweep_jobs({"lr": [1]}, [0]), tmp_path / "s.jsonl")


def test_stat_and_groups() -> None:
    s = Stat.of([1, 2, 3, 4, None, float("nan")], scale=10)
    assert (s.n, s.mean, s.median, s.max) == (4, 25.0, 25.0, 40.0)
    assert s.p95 == pytest.approx(38.5) and s.cell(0) == "25 (11)"
    empty = Stat.of([])
    assert empty.cell() == "-" and empty.value("p95") == "-"
    recs = [{"f": "a", "success": True, "t": 1.0, "failure_reason": None},
            {"f": "a", "success": False, "t": 9.0, "failure_reason": "timeout"},
            {"f": "b", "success": False, "t": None, "failure_reason": "error: KeyError: 'x'"},
            {"f": "b", "success": False, "t": None, "failure_reason": "error: KeyError: 'y'"}]
    a, b = summarize(recs, ("f",), {"t": ("t", 1.0)})
    assert a.key == ("a",) and a.success_pct == 50 and a.stats["t"].max == 1.0
    assert a.failures_text() == "timeout 1"
    assert b.success_pct == 0 and b.stats["t"].cell() == "-"
    assert b.failures_text() == "error: KeyError 2"


def test_progress_on_a_pipe_prints_plain_lines_not_frames() -> None:
    buf = io.StringIO()
    with Progress(3, "bench", "plan", every_s=0.0, stream=buf, tty=False) as bar:
        for ok in (True, False, True):
            bar.update({"success": ok})
    lines = buf.getvalue().splitlines()
    assert lines[-1].startswith("bench: 3/3 plans done (1 failed)")
    assert "\r" not in buf.getvalue() and len(lines) == 3
    quiet = io.StringIO()
    with Progress(100, "x", every_s=60.0, stream=quiet, tty=False) as bar:
        for _ in range(50):
            bar.update()
    assert quiet.getvalue() == ""


def test_progress_shows_a_postfix_and_no_failures_without_records() -> None:
    buf = io.StringIO()
    with Progress(2, "bc", "epoch", every_s=0.0, stream=buf, tty=False) as bar:
        bar.update(val_mse="0.0200")
        bar.update(val_mse="0.0150")
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("bc: 1/2 epochs done, ") and lines[0].endswith("val_mse 0.0200")
    assert lines[1].endswith("val_mse 0.0150") and "failed" not in buf.getvalue()
