"""Keeping a run's small records beside the docs, so that pages regenerate without ``runs/``.

``runs/`` is not committed (models, checkpoints, TensorBoard logs and Monitor CSVs are large
and are lost between sessions). :func:`keep_records` copies what ``relopush compare`` reads
into ``docs/records/<run name>/``: ``run.json``, ``learning.jsonl`` (the learning curve),
``eval*.jsonl`` (the harness's episode records), ``curriculum.json``, ``model.json`` (the
final policy's metadata) and the last checkpoint's ``state.json`` (steps, wall-clock), plus a
``progress.csv`` of the training episodes (one row per episode: env steps at its end, return,
length, success) built from the Monitor files. A records file (the expert's ``relopush eval``
JSONL) is copied as it is.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

__all__ = ["RUN_FILES", "keep_records", "progress_rows"]

#: Files of a run directory that a kept record holds (when present).
RUN_FILES = ("run.json", "learning.jsonl", "curriculum.json", "model.json")


def progress_rows(run: Path) -> list[tuple[float, float, int, int]]:
    """``(wall time [s], return, length, success)`` of every Monitor episode, in order.

    Monitor CSVs (``monitor/**/*.monitor.csv``) carry each episode's end time ``t`` since its
    session (a curriculum stage, a resumed session) started: sessions in order of their
    folders (``monitor/``, ``stage0``, ``stage1`` ..., ``resume_<steps>``), episodes by ``t``
    within a session, each session's times offset by the previous one's last.
    """
    groups: dict[Path, list[Path]] = {}
    for path in run.glob("monitor/**/*.monitor.csv"):
        groups.setdefault(path.parent, []).append(path)
    rows: list[tuple[float, float, int, int]] = []
    offset = 0.0
    for folder in sorted(groups, key=lambda d: (len(d.parts), len(d.name), d.name)):
        session = []
        for path in groups[folder]:
            with open(path, encoding="utf-8") as f:
                next(f)  # the JSON header line
                for r in csv.DictReader(f):
                    success = r.get("is_success", "False") in ("True", "1", "1.0")
                    session.append((offset + float(r["t"]), float(r["r"]), int(r["l"]),
                                    int(success)))
        session.sort()
        rows += session
        offset = rows[-1][0] if rows else offset
    return rows


def _write_progress(run: Path, dest: Path) -> None:
    rows = progress_rows(run)
    if not rows:
        return
    with open(dest / "progress.csv", "w", encoding="utf-8", newline="") as f:
        out = csv.writer(f)
        out.writerow(["episode", "env_steps", "wall_s", "return", "length", "success"])
        steps = 0
        for i, (t, ret, length, success) in enumerate(rows):
            steps += length
            out.writerow([i, steps, f"{t:.2f}", f"{ret:.4f}", length, success])


def keep_records(source: Path, into: Path) -> Path:
    """Copy the records of ``source`` (a run directory or a JSONL file) into ``into``.

    Returns:
        The kept copy: ``into/<run name>/`` or ``into/<file name>``.

    Raises:
        ValueError: ``source`` is neither a run directory nor a file.
    """
    into.mkdir(parents=True, exist_ok=True)
    if source.is_file():
        dest = into / source.name
        if source.resolve() != dest.resolve():
            shutil.copyfile(source, dest)
        return dest
    if not (source / "run.json").is_file():
        raise ValueError(f"{source}: neither a run directory (run.json) nor a records file")
    dest = into / source.name
    if source.resolve() == dest.resolve():
        return dest
    dest.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        if (source / name).is_file():
            shutil.copyfile(source / name, dest / name)
    for path in sorted(source.glob("eval*.jsonl")):
        shutil.copyfile(path, dest / path.name)
    state = source / "checkpoints" / "latest.state.json"
    if state.is_file():
        shutil.copyfile(state, dest / "state.json")
    _write_progress(source, dest)
    return dest
