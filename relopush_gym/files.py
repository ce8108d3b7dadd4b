"""Atomic file writes: the project's one home for temp file + fsync + rename.

A reader (or a crash) sees either the old file or the new one, never half of one. Every
writer of the project goes through :func:`atomic_path` (a temp path beside the target,
renamed onto it on success and removed on failure) or :func:`commit` (the rename itself, for
a file or a directory staged elsewhere in the same folder). ``tests/test_architecture.py``
fails on an ``os.replace`` / ``os.rename`` anywhere else.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def _fsync_file(path: Path) -> None:
    if path.is_file():
        with open(path, "rb+") as f:
            os.fsync(f.fileno())


def commit(staged: str | Path, final: str | Path) -> Path:
    """Rename ``staged`` onto ``final`` atomically (a file or a directory); returns ``final``."""
    os.replace(staged, final)
    return Path(final)


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temp path beside ``path``; on a clean exit fsync it and rename it onto ``path``.

    Args:
        path: The file to write.
        suffix: Ending of the temp name, for writers that infer the format from it (for
            example ``".zip"`` for SB3's ``save``).

    On an exception the temp file (or folder) is removed and ``path`` is left as it was.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp{suffix}")
    try:
        yield tmp
        _fsync_file(tmp)
        commit(tmp, final)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_json(path: str | Path, data: Any, **dumps: Any) -> Path:
    """Write ``data`` as JSON (``json.dumps`` keyword arguments ``dumps``) atomically."""
    return write_text(path, json.dumps(data, **dumps) + "\n")
