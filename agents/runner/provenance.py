"""Where and with what a record was made: package version, git commit, machine and load."""

from __future__ import annotations

import os
import platform
import socket
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any

_ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=1)
def package_version() -> str:
    """The installed ``relopush`` version, or the source tree's."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("relopush")
    except PackageNotFoundError:
        import relopush_gym

        return str(relopush_gym.__version__)


@lru_cache(maxsize=1)
def git_commit() -> str | None:
    """HEAD of the source tree (``+dirty`` when it has uncommitted changes), or None."""
    def git(*argv: str) -> str:
        return subprocess.run(["git", "-C", str(_ROOT), *argv], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()

    try:
        head = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


@lru_cache(maxsize=1)
def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def usable_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def load_average() -> tuple[float, float, float]:
    """The 1/5/15-minute load average (NaN where the OS has none)."""
    return os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3


def machine() -> dict[str, Any]:
    """This machine now: host, platform, CPU model, cores, 1/5/15-minute load average.

    The project's one machine description: every record, benchmark and page names the
    machine through it (``tests/test_architecture.py`` fails on a second copy).
    """
    load = load_average()
    return {"host": socket.gethostname(), "platform": platform.platform(),
            "python": platform.python_version(), "cpu": _cpu_model(),
            "cores": usable_cores(), "loadavg": [round(v, 2) for v in load]}


def code() -> dict[str, Any]:
    """The code part of a record: package version and git commit."""
    return {"version": package_version(), "git_commit": git_commit()}


def machine_line(m: dict[str, Any] | None = None) -> str:
    """One line naming a machine (as :func:`machine` describes it)."""
    m = machine() if m is None else m
    load = " ".join(f"{v:.2f}" for v in m["loadavg"])
    return f"{m['platform']}; {m['cpu']}; {m['cores']} cores; load average {load}"
