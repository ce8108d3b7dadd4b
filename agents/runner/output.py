"""The JSON-lines output: path checks, the ``OUT.part`` stream and reading records back.

Every record is one ``os.write`` of one whole line on an ``O_APPEND`` descriptor, followed by
``fsync``: a SIGKILL can lose the job in flight but never tears a finished line. The reader
skips a torn last line (and says so in the log), so ``--resume`` recovers from any kill.
"""

from __future__ import annotations

import json
import logging
import os
import stat
from pathlib import Path
from typing import Any

from relopush_gym.files import commit, write_text

log = logging.getLogger(__name__)


class OutputError(ValueError):
    """``--out`` cannot be used as asked; the message names the path and what is wrong."""


def part_path(out: Path) -> Path:
    """Where the stream goes until the run completes: ``OUT.part``."""
    return out.with_name(out.name + ".part")


def _check_existing(path: Path, label: str, resume: bool, force: bool) -> None:
    try:
        st = path.stat()
    except FileNotFoundError:
        if path.is_symlink():
            raise OutputError(f"{label} {path} is a dangling symlink") from None
        return
    except NotADirectoryError:
        raise OutputError(f"{label} {path}: a parent is not a directory") from None
    if stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{label} {path} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{label} {path} is not a regular file (a device, pipe or socket)")
    if not (resume or force):
        raise OutputError(f"{label} {path} exists; pass --resume to continue it or --force "
                          f"to replace it")


def check_out_path(out: str | Path, resume: bool = False, force: bool = False) -> Path:
    """Check that ``out`` can take a run's results, before anything runs; write nothing.

    Raises:
        OutputError: ``out`` (or ``out.part``) is a directory, a device or another
            non-regular file; exists without ``resume`` or ``force``; both flags are given;
            or its folder is not a writable directory.
    """
    if resume and force:
        raise OutputError("--resume and --force exclude each other")
    path = Path(out)
    if str(out) == "" or path.name in ("", ".", ".."):
        raise OutputError(f"--out {str(out)!r} does not name a file")
    _check_existing(path, "--out", resume, force)
    _check_existing(part_path(path), "--out's partial file", resume, force)
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"--out {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"--out {path}: directory {parent} is not writable")
    return path


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """The valid JSON records of a JSON-lines file (a torn or blank line is skipped)."""
    records = []
    with open(path, "rb") as f:
        for n, raw in enumerate(f, 1):
            try:
                rec = json.loads(raw)
            except ValueError:
                log.warning("%s line %d is not a whole JSON record; skipped", path, n)
                continue
            if isinstance(rec, dict):
                records.append(rec)
    return records


class Sink:
    """The ``OUT.part`` stream: whole fsynced lines, then an atomic rename to ``OUT``."""

    def __init__(self, out: Path, keep: list[dict[str, Any]]) -> None:
        """Start ``OUT.part`` afresh holding the records in ``keep`` (resumed ones)."""
        self.out, self.part = out, part_path(out)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        write_text(self.part, "".join(json.dumps(r) + "\n" for r in keep))
        self._fd: int | None = os.open(self.part, os.O_WRONLY | os.O_APPEND)

    def write(self, record: dict[str, Any]) -> None:
        """Append one record as one whole line, on disk before this returns."""
        if self._fd is None:
            raise ValueError(f"{self.part} is closed")
        data = (json.dumps(record, allow_nan=True) + "\n").encode()
        written = os.write(self._fd, data)
        if written != len(data):  # pragma: no cover - a full disk
            raise OSError(f"short write to {self.part}: {written} of {len(data)} bytes")
        os.fsync(self._fd)

    def close(self, complete: bool) -> Path:
        """Close; rename ``OUT.part`` to ``OUT`` when ``complete``. Returns the file's path."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if complete:
            commit(self.part, self.out)
            return self.out
        return self.part
