"""The original C++/ROS ReloPush as one side of ``scripts.experiments.compare_original``.

A private ROS master on 127.0.0.1 and the binary run once per instance, with the line its
timing patch prints parsed (docs/benchmarks_planner.md, "Against the C++ original").
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from relopush_gym.tasks.instances import PAPER_FILES

ROSMASTER = "/usr/bin/rosmaster"
HOST = "127.0.0.1"
TIMING_RE = re.compile(r"RELOPUSH_TIMING success=(\d) allplan_us=(\d+) wall_us=(-?\d+) "
                       r"proc_cpu_us=(-?\d+) thread_cpu_us=(-?\d+)"
                       r"(?: draw_wall_us=(-?\d+) draw_cpu_us=(-?\d+))?")

Record = dict[str, Any]


# --- the ROS master -------------------------------------------------------------------------

def ros_env(port: int, ros_home: Path) -> dict[str, str]:
    """The environment of rosmaster and the C++ node: ROS bound to 127.0.0.1:``port``."""
    return {"PATH": "/usr/bin:/bin:/usr/sbin:/sbin",
            "ROS_MASTER_URI": f"http://{HOST}:{port}", "ROS_IP": HOST,
            "ROS_HOME": str(ros_home), "ROS_LOG_DIR": str(ros_home / "log"),
            "HOME": os.environ.get("HOME", "/root")}


def master_up(port: int, timeout_s: float = 1.0) -> bool:
    """Whether something accepts connections on 127.0.0.1:``port`` within ``timeout_s`` [s]."""
    try:
        with socket.create_connection((HOST, port), timeout=timeout_s):
            return True
    except OSError:
        return False


def start_master(port: int, env: dict[str, str], wait_s: float = 10.0
                 ) -> subprocess.Popen[bytes] | None:
    """Start a private rosmaster unless one answers; returns it, or None when one answered.

    Raises:
        RuntimeError: rosmaster is missing, exits, or does not answer within ``wait_s`` [s].
    """
    if master_up(port):
        return None
    if not os.access(ROSMASTER, os.X_OK):
        raise RuntimeError(f"no ROS master on {HOST}:{port} and no {ROSMASTER} to start one")
    log_dir = Path(env["ROS_LOG_DIR"])
    log_dir.mkdir(parents=True, exist_ok=True)
    with open(log_dir / f"rosmaster_{port}.log", "ab") as log:
        proc = subprocess.Popen([ROSMASTER, "--core", "-p", str(port)], env=env,
                                stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"rosmaster exited with {proc.returncode}; see {log.name}")
        if master_up(port, 0.2):
            return proc
        time.sleep(0.1)
    stop_master(proc)
    raise RuntimeError(f"rosmaster did not answer on {HOST}:{port} within {wait_s:.0f} s")


def stop_master(proc: subprocess.Popen[bytes] | None) -> None:
    """Stop a master :func:`start_master` started (SIGTERM, then SIGKILL after 10 s)."""
    if proc is None or proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(10)


# --- the binary ---------------------------------------------------------------------------

def parse_timing(output: str) -> Record | None:
    """The ``RELOPUSH_TIMING`` line of the binary's ``output`` in ms, or None without one."""
    m = TIMING_RE.search(output)
    if m is None:
        return None
    ok, allplan, wall, cpu, thread = (int(x) for x in m.groups()[:5])
    out: Record = {"success": bool(ok), "wall_ms": wall / 1e3, "cpu_ms": cpu / 1e3,
                   "thread_cpu_ms": thread / 1e3, "allplan_ms": allplan / 1e3}
    if m.group(6) is not None:  # the edge visualisation inside that region, summed
        out.update(draw_wall_ms=int(m.group(6)) / 1e3, draw_cpu_ms=int(m.group(7)) / 1e3)
    return out


def _text(x: str | bytes | None) -> str:
    return x.decode(errors="replace") if isinstance(x, bytes) else (x or "")


@dataclass(frozen=True)
class CppSide:
    """The original binary, one fresh process per instance."""

    binary: Path
    cwd: Path
    env: dict[str, str]
    timeout_s: float

    def __call__(self, name: str, index: int) -> Record:
        """Run instance ``index`` of paper file ``name``; times in ms, process wall in s."""
        (self.cwd / "src/reloPush/log/raw").mkdir(parents=True, exist_ok=True)  # leave_log=1
        argv = [str(self.binary), PAPER_FILES[name], str(index), "1", "proposed"]
        rc: int | str
        t0 = time.perf_counter()
        try:
            p = subprocess.run(argv, env=self.env, cwd=self.cwd, capture_output=True,
                               text=True, errors="replace", timeout=self.timeout_s)
            out, rc = p.stdout + p.stderr, p.returncode
        except subprocess.TimeoutExpired as e:
            out, rc = _text(e.stdout) + _text(e.stderr), "timeout"
        process_wall_s = time.perf_counter() - t0
        timing = parse_timing(out)
        if timing is None:
            return {"success": False, "wall_ms": None, "cpu_ms": None, "rc": rc,
                    "error": "no RELOPUSH_TIMING line", "tail": out[-400:],
                    "process_wall_s": process_wall_s}
        return {**timing, "rc": rc, "process_wall_s": process_wall_s}


__all__ = ["CppSide", "HOST", "master_up", "parse_timing", "ros_env", "start_master",
           "stop_master"]
