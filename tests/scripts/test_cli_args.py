"""Every bad argument: one line naming the value, exit 2, no traceback, no file."""

from __future__ import annotations

from pathlib import Path

import pytest

from scripts.cli import main

#: (argv with {d} for a scratch folder, text the one line must contain)
CASES = [
    ("run --seed -1", "--seed: must be in [0, 4294967295], got -1"),
    ("eval --seed -1 --out {d}/o.jsonl", "--seed"),
    ("run --env Nope-v0", "unknown env 'Nope-v0'"),
    ("eval --env Nope-v0 --out {d}/o.jsonl", "unknown env 'Nope-v0'"),
    ("run --time-budget 0", "--time-budget: must be > 0.0, got 0"),
    ("bench --instances m3 --time-budget 0 --out {d}/o.jsonl", "--time-budget"),
    ("plan --instances m3 --index 0 --time-budget -1", "--time-budget"),
    ("run --margin nan", "--margin: must be finite, got 'nan'"),
    ("eval --margin inf --out {d}/o.jsonl", "--margin: must be finite"),
    ("run --cruise-speed 0", "--cruise-speed: must be in (0.0, 1.0], got 0"),
    ("run --cruise-speed 100", "--cruise-speed: must be in (0.0, 1.0], got 100"),
    ("eval --episodes -3 --out {d}/o.jsonl", "--episodes: must be >= 1, got -3"),
    ("eval --instances m3 --episodes 101 --out {d}/o.jsonl", "--episodes 101 needs 101 lines"),
    ("eval --out {d}", "is a directory"),
    ("bench --instances m3 --out {d}", "is a directory"),
    ("eval --out /dev/full", "/dev/full is not a regular file"),
    ("eval --out /dev/null", "/dev/null is not a regular file"),
    ("bench --instances m3 --out /dev/null", "/dev/null is not a regular file"),
    ("eval --out {d}/exists.jsonl", "exists; pass --resume"),
    ("bench --instances m3 --out {d}/exists.jsonl", "exists; pass --resume"),
    ("bench --instances m3 --out {d}/exists.jsonl --resume --force", "exclude each other"),
    ("bench --instances m3 --limit 0 --out {d}/o.jsonl", "--limit: must be >= 1, got 0"),
    ("bench --instances m3 --limit -1 --out {d}/o.jsonl", "--limit: must be >= 1, got -1"),
    ("bench --instances {d}/empty.txt --out {d}/o.jsonl", "holds no instance"),
    ("eval --instances {d}/empty.txt --out {d}/o.jsonl", "holds no instance"),
    ("bench --instances {d}/nope.txt --out {d}/o.jsonl", "not found"),
    ("bench --instances {d}/bad.txt --out {d}/o.jsonl", "bad.txt"),
    ("bench --instances m3 --workers 0 --out {d}/o.jsonl", "--workers must be in 1..,got 0"),
    ("bench --instances m3 --workers -1 --out {d}/o.jsonl", "--workers must be in 1..,got -1"),
    ("bench --instances m3 --workers 1000 --out {d}/o.jsonl",
     "--workers must be in 1..,got 1000"),
    ("eval --workers 0 --out {d}/o.jsonl", "--workers must be in 1..,got 0"),
    ("eval --workers 1000 --out {d}/o.jsonl --backend ray", "--workers must be in 1..,got 1000"),
    ("env-bench --steps -5", "--steps: must be >= 5, got -5"),
    ("env-bench --repeats 0", "--repeats"),
    ("env-bench --ids Nope-v0", "unknown env"),
    ("run --speedup 0", "--speedup: must be in (0.0, 1000.0], got 0"),
    ("run --index 3", "--index 3 needs --instances"),
    ("run --instances m3 --index 100", "--index 100 outside 0..99 of m3"),
    ("run --plot {d}", "is a directory"),
    ("run --video /dev/null", "not a regular file"),
    ("plan --instances m3 --index 100", "--index 100 outside 0..99"),
    ("plan --instances m3 --index -1", "--index: must be >= 0"),
    ("plan --instances m3 --index 0 --workspace 4by5", "workspace must look like 4x5.2"),
    ("bench --instances m3 --seed 3 --out {d}/o.jsonl", "unrecognized arguments: --seed 3"),
    ("collect --env ReloPush-Push1-v0 --out {d}/c --dataset-id a/b/c-v0 --burst-steps x",
     "--burst-steps: not an integer: 'x'"),
    ("collect --env ReloPush-Push1-v0 --out {d}/c --dataset-id a/b/c-v0 --burst-steps 5,2",
     "--burst-steps: must be LO,HI with 1 <= LO <= HI, got '5,2'"),
    ("collect --env ReloPush-Push1-v0 --out {d}/c --dataset-id a/b/c-v0 --action-noise -1",
     "--action-noise: must be >= 0.0, got -1"),
    ("collect --env ReloPush-Push1-v0 --out {d}/c --dataset-id a/b/c-v0 --burst-rate 2",
     "--burst-rate: must be in [0.0, 1.0], got 2"),
    ("reproduce --workers 0", "--workers must be in 1..,got 0"),
    ("reproduce --results {d}/exists.jsonl", "is not a directory"),
    ("reproduce --doc {d}", "is a directory"),
    ("reproduce --doc /dev/null", "not a regular file"),
    ("sweep --grid [1] --out {d}/o.jsonl", "must be a JSON object"),
    ("sweep --grid {{\"lr\":[]}} --out {d}/o.jsonl", "non-empty list"),
    ("sweep --grid {{\"lr\":[1]}} --seeds -2 --out {d}/o.jsonl", "--seeds"),
]


@pytest.mark.parametrize(("argv", "needle"), CASES, ids=[c[0] for c in CASES])
def test_bad_argument_is_one_line_exit_2_nothing_written(
        argv: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty.txt").write_text("")
    (tmp_path / "bad.txt").write_text("this is not an instance line\n")
    (tmp_path / "exists.jsonl").write_text('{"old": 1}\n')
    before = sorted(p.name for p in tmp_path.iterdir())
    try:
        rc = main(argv.format(d=tmp_path).split())
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for part in needle.split(",", 1) if ",got" in needle else [needle]:
        assert part in lines[0], lines[0]
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "exists.jsonl").read_text() == '{"old": 1}\n'


def test_every_registered_id_is_a_valid_env_argument() -> None:
    import gymnasium as gym

    import relopush_gym
    from scripts.cli.args import env_id

    assert {"ReloPush-Push1-v0", "ReloPush-Reach-v0", "ReloPush-m8-v0"} <= set(relopush_gym.ENV_IDS)
    for name in relopush_gym.ENV_IDS:
        assert env_id(name) == name and name in gym.registry
