"""``relopush compare`` renders a page from two tiny runs; ``relopush train`` rejects bad
arguments with one line and exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scripts.cli import main

HERE = Path(__file__).parent
TINY = ["--config", str(HERE / "tiny.yml"), "--eval-freq", "64", "--eval-episodes", "1",
        "--checkpoint-freq", "64", "--no-progress"]


def test_compare_renders_tables_and_curves_from_two_tiny_runs(tmp_path, capsys) -> None:
    runs = []
    for seed in (0, 1):
        run = tmp_path / f"ppo_s{seed}"
        assert main(["train", "--algo", "ppo", "--env", "ReloPush-Random-v0", "--timesteps",
                     "128", "--seed", str(seed), "--out", str(run), *TINY]) == 0
        assert main(["eval", "--policy", f"ppo:{run / 'model.zip'}", "--env",
                     "ReloPush-Random-v0", "--episodes", "2", "--seed", "100000",
                     "--out", str(run / "eval.jsonl")]) == 0
        runs.append(run)
    expert = tmp_path / "expert.jsonl"
    rec = json.loads((runs[0] / "eval.jsonl").read_text().splitlines()[0])
    expert.write_text(json.dumps(rec | {"policy": "expert", "success": True}) + "\n")
    page = tmp_path / "docs" / "results.md"
    assert main(["compare", *map(str, runs), str(expert), "--out", str(page)]) == 0
    text = page.read_text()
    assert "## ReloPush-Random-v0" in text and "do not edit" in text
    row = next(line for line in text.splitlines() if line.startswith("| ppo |"))
    assert row.split("|")[2].strip() == "2" and row.split("|")[3].strip() == "4"
    assert "| expert | 1 | 1 | 100.0 |" in text
    assert (tmp_path / "docs" / "results" / "ReloPush-Random-v0.png").stat().st_size > 1000
    assert main(["compare", str(tmp_path / "nothing.jsonl"), "--out", str(page)]) == 2


@pytest.mark.parametrize("argv,needle", [
    (["--algo", "ppo", "--env", "Nope-v0", "--out", "x"], "--env 'Nope-v0' is not registered"),
    (["--algo", "ppo", "--her", "--env", "ReloPush-m3-v0", "--out", "x"], "off-policy"),
    (["--algo", "sac", "--env", "ReloPush-m3-v0", "--timesteps", "0", "--out", "x"],
     "timesteps must be >= 1"),
    (["--algo", "ppo", "--env", "ReloPush-m3-v0", "--env-kwargs", '{"n_boxez": 1}',
      "--out", "x"], "n_boxez"),
    (["--algo", "ppo", "--env", "ReloPush-m3-v0", "--config", "missing.yml", "--out", "x"],
     "not found"),
    (["--resume", "no_such_run"], "no run.json"),
])
def test_train_rejects_bad_arguments_up_front(tmp_path, capsys, argv, needle) -> None:
    argv = [a if a != "x" else str(tmp_path / "x") for a in argv]
    assert main(["train", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and err.startswith("relopush train:")
    assert not (tmp_path / "x").exists()


def test_records_of_a_fine_tuned_model_are_labelled_by_what_it_started_from(tmp_path) -> None:
    from agents.rl.results import load_source

    model = tmp_path / "ppo_x.zip"
    model.write_bytes(b"")
    records = tmp_path / "r.jsonl"
    records.write_text(json.dumps({"policy": f"ppo:{model}", "env_id": "E"}) + "\n")
    assert load_source(records)[0].label == "ppo"  # no metadata: the algo alone
    model.with_suffix(".json").write_text(json.dumps({"init": {"algo": "bc"}}))
    assert load_source(records)[0].label == "bc+ppo"
