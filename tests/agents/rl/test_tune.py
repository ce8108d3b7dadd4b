"""``relopush tune``: an Optuna study on a tiny budget, stored, resumed, pruned by the median."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from agents.rl.tune import TrialReporter, TuneConfig, tune  # noqa: E402
from scripts.cli import main  # noqa: E402

HERE = Path(__file__).parent


def _cfg(tmp_path: Path, n: int, storage: str) -> TuneConfig:
    return TuneConfig(env_id="ReloPush-Random-v0", out=str(tmp_path / "tune"),
                      storage=str(tmp_path / storage), n_trials=n, timesteps=128,
                      n_evaluations=2, eval_episodes=1, config=str(HERE / "tiny.yml"),
                      n_startup_trials=1)


@pytest.mark.parametrize("storage", ["study.db", "study.journal"])
def test_a_study_runs_stores_and_resumes(tmp_path, storage) -> None:
    first = tune(_cfg(tmp_path, 2, storage))
    assert first["n_trials"] == 2
    # an interrupted session leaves a RUNNING trial: the next session marks it FAIL
    study = optuna.load_study(study_name="relopush", storage=tune_storage(tmp_path, storage))
    study.ask()
    second = tune(_cfg(tmp_path, 3, storage))
    states = [t["state"] for t in second["trials"]]
    assert states.count("FAIL") == 1 and len(states) == 4
    assert sum(s in ("COMPLETE", "PRUNED") for s in states) == 3
    trial = tmp_path / "tune" / "trial_000"
    assert (trial / "hyperparams.yml").is_file() and (trial / "run" / "model.zip").is_file()
    summary = json.loads((tmp_path / "tune" / "summary.json").read_text())
    assert summary["n_trials"] == 4 and summary["best"] is not None


def tune_storage(tmp_path: Path, storage: str):
    from agents.rl.tune import open_storage

    return open_storage(str(tmp_path / storage))


class _Trial:
    def __init__(self, prune_after: int) -> None:
        self.reports: list[tuple[float, int]] = []
        self.prune_after = prune_after

    def report(self, value: float, step: int) -> None:
        self.reports.append((value, step))

    def should_prune(self) -> bool:
        return len(self.reports) >= self.prune_after


def test_the_reporter_reports_each_evaluation_once_and_stops_when_pruned(tmp_path) -> None:
    rows = [{"success_rate": 0.5, "mean_return": 10.0}, {"success_rate": 1.0, "mean_return": 0.0}]
    (tmp_path / "learning.jsonl").write_text(json.dumps(rows[0]) + "\n")
    reporter = TrialReporter(_Trial(prune_after=2), tmp_path)
    assert reporter._on_step() and reporter._on_step()
    with open(tmp_path / "learning.jsonl", "a") as f:
        f.write(json.dumps(rows[1]) + "\n")
    assert not reporter._on_step() and reporter.pruned
    assert reporter.trial.reports == [(pytest.approx(0.501), 1), (1.0, 2)]


def test_tune_cli_rejects_bad_counts(tmp_path, capsys) -> None:
    assert main(["tune", "--env", "ReloPush-Random-v0", "--trials", "0", "--storage",
                 str(tmp_path / "s.db"), "--out", str(tmp_path / "t")]) == 2
    assert "n_trials must be >= 1" in capsys.readouterr().err
