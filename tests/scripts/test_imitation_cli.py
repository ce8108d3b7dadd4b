"""``relopush collect`` / ``imitate``: bad input is a clear error that names what is wrong."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from scripts.cli import main


def _collect(tmp_path: Path, *extra: str) -> list[str]:
    return ["collect", "--env", "ReloPush-Random-v0", "--episodes", "1", "--out",
            str(tmp_path), "--dataset-id", "relopush/random1/expert-v0", *extra]


def test_collect_rejects_a_malformed_dataset_id(tmp_path: Path) -> None:
    args = _collect(tmp_path)
    args[args.index("--dataset-id") + 1] = "no-version"
    with pytest.raises(SystemExit, match="Malformed dataset ID"):
        main(args)


def test_collect_rejects_a_bad_obs_mode_before_collecting(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="obs_mode"):
        main(_collect(tmp_path, "--obs-mode", "telepathy"))
    assert not (tmp_path / ".shards").exists()


def test_collect_rejects_an_unknown_env(tmp_path: Path) -> None:
    args = _collect(tmp_path)
    args[args.index("--env") + 1] = "ReloPush-Nowhere-v0"
    with pytest.raises(SystemExit, match="Nowhere"):
        main(args)


def test_collect_rejects_bad_env_kwargs_json(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="not JSON"):
        main(_collect(tmp_path, "--env-kwargs", "{n_boxes: 1"))


def test_imitate_names_a_missing_dataset(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="not found"):
        main(["imitate", "--algo", "bc", "--root", str(tmp_path), "--dataset",
              "relopush/none/expert-v0", "--out", str(tmp_path / "out")])


def _imitate_args(tmp_path: Path, *extra: str) -> argparse.Namespace:
    from scripts.cli import imitate_cmd

    parser = argparse.ArgumentParser()
    imitate_cmd.add_arguments(parser)
    return parser.parse_args(["--algo", "dagger", "--root", str(tmp_path), "--dataset",
                              "a/b-v0", "--out", str(tmp_path), *extra])


def test_imitate_builds_the_takeover_settings_and_names_a_bad_one(tmp_path: Path) -> None:
    from scripts.cli.imitate_cmd import _spec

    dagger = _spec(_imitate_args(tmp_path, "--mixing", "takeover", "--failure-switches", "2",
                                 "--retrain")).dagger
    assert dagger.mixing == "takeover" and dagger.retrain
    assert dagger.takeover.failure_switches == 2 and dagger.takeover.noise.sigma == 0.1
    with pytest.raises(ValueError, match="switches"):
        _spec(_imitate_args(tmp_path, "--failure-switches", "-1"))
