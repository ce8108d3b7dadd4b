"""A private ROS 1 master on 127.0.0.1 for tests, benchmarks and the simulated car.

:class:`LocalMaster` runs Debian's ``rosmaster`` (the Python package, with this
interpreter) on a non-default port with ``ROS_HOME`` and ``ROS_LOG_DIR`` in a directory of
the caller's, so nothing touches a real robot's master or the user's ``~/.ros``
(``ecosystem_interfaces.md`` section 2.6). :func:`ros_environ` is the environment that
points a process at it; set it before ``rospy`` is imported.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from agents.car.mushr import probe_master

_MAIN = "import sys, rosmaster.main; rosmaster.main.rosmaster_main(sys.argv)"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def ros_environ(port: int, home: Path, base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default ``os.environ``) pointed at the master on ``127.0.0.1:port``."""
    env = dict(os.environ if base is None else base)
    home.mkdir(parents=True, exist_ok=True)
    env.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1", ROS_HOME=str(home), ROS_LOG_DIR=str(home / "log"))
    return env


class LocalMaster:
    """``rosmaster --core`` on ``127.0.0.1:port`` as a child process (a context manager).

    Args:
        home: ROS_HOME for the master (logs go to ``home/log``).
        port: TCP port (default: a free one).
    """

    def __init__(self, home: Path, port: int | None = None) -> None:
        self.home, self.port = home, port or free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self._proc: subprocess.Popen[bytes] | None = None

    def start(self, timeout: float = 10.0) -> LocalMaster:
        """Start the master and wait until it answers (polled every 0.1 s).

        Raises:
            RuntimeError: It did not come up within ``timeout`` seconds.
        """
        env = ros_environ(self.port, self.home)
        log = open(self.home / "rosmaster.out", "ab")  # noqa: SIM115 (lives with the child)
        self._proc = subprocess.Popen(
            [sys.executable, "-c", _MAIN, "--core", "-p", str(self.port)], env=env,
            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        log.close()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if probe_master(self.uri, 0.3)[0]:
                return self
            if self._proc.poll() is not None:
                break
            time.sleep(0.1)
        self.kill()
        raise RuntimeError(f"rosmaster on port {self.port} did not start; see "
                           f"{self.home / 'rosmaster.out'}")

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Kill the master (default SIGKILL, as a crash) and reap it."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.send_signal(sig)
            self._proc.wait(timeout=10)
        self._proc = None

    def __enter__(self) -> LocalMaster:
        return self.start() if self._proc is None else self

    def __exit__(self, *exc: object) -> None:
        self.kill(signal.SIGTERM)
