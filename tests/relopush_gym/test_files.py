"""Atomic writes: the file is whole or untouched, and no temp file is left behind."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from relopush_gym.files import atomic_path, commit, write_json, write_text


def test_write_replaces_whole_and_leaves_no_temp(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "a.json"
    write_json(out, {"x": 1}, indent=1)
    write_text(out.with_suffix(".txt"), "hello")
    assert json.loads(out.read_text()) == {"x": 1}
    assert out.with_suffix(".txt").read_text() == "hello"
    assert sorted(p.name for p in out.parent.iterdir()) == ["a.json", "a.txt"]


def test_a_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    out = tmp_path / "a.txt"
    write_text(out, "old")
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert out.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_commit_moves_a_staged_directory(tmp_path: Path) -> None:
    staged = tmp_path / "staged"
    staged.mkdir()
    (staged / "f").write_text("1")
    final = commit(staged, tmp_path / "final")
    assert (final / "f").read_text() == "1" and not staged.exists()
