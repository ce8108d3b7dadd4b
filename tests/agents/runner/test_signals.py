"""A SIGKILL leaves every finished line valid; Ctrl-C keeps what finished and exits 130."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from agents.runner import Job, read_records, run_jobs
from agents.runner.output import part_path

ROOT = Path(__file__).resolve().parents[3]
CHILD = """
import sys
from agents.runner import Job, run_jobs
jobs = [Job("echo", {"sleep_s": 0.05, "pad": "x" * 5000}, k) for k in range(400)]
run_jobs(jobs, sys.argv[1], workers=int(sys.argv[2]))
"""


def _wait_lines(path: Path, n: int, proc: subprocess.Popen[bytes], timeout: float = 60) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        if path.exists() and path.read_bytes().count(b"\n") >= n:
            return
        time.sleep(0.02)
    raise AssertionError(f"{path} did not reach {n} lines (rc {proc.poll()})")


def _default_sigint() -> None:
    # A shell's background job starts with SIGINT ignored (or blocked, under some launchers),
    # and Python keeps an ignored SIGINT; the child must see Ctrl-C as a terminal's
    # foreground process does.
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _spawn(argv: list[str], new_session: bool = False) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, preexec_fn=_default_sigint,
                            start_new_session=new_session)


def _kill_group(proc: subprocess.Popen[bytes]) -> None:
    """Kill what a SIGKILLed parent left: its pool workers live on as orphans otherwise."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def test_sigkill_leaves_every_finished_line_valid_and_resume_finishes(tmp_path: Path) -> None:
    for workers in (1, 2):
        out = tmp_path / f"r{workers}.jsonl"
        # Its own session, so that the workers the kill orphans can be found and ended.
        proc = _spawn([sys.executable, "-c", CHILD, str(out), str(workers)], new_session=True)
        try:
            _wait_lines(part_path(out), 5, proc)
            proc.kill()  # the parent alone, as a crash would
            proc.wait(timeout=30)
        finally:
            _kill_group(proc)
        raw = part_path(out).read_bytes()
        assert raw.endswith(b"\n")
        lines = [json.loads(x) for x in raw.splitlines()]
        assert len(lines) >= 5 and not out.exists()
        jobs = [Job("echo", {"sleep_s": 0.0, "pad": "x" * 5000}, k) for k in range(400)]
        # the killed run's settings differ (sleep_s); its records are kept, not mixed in
        assert {r["settings"]["sleep_s"] for r in lines} == {0.05}
        done = len(lines)
        resumed = [Job(j.kind, {**j.settings, "sleep_s": 0.05}, j.index) for j in jobs[:done + 3]]
        s = run_jobs(resumed, out, resume=True)
        assert (s.n_resumed, s.n_ran) == (done, 3) and len(read_records(out)) == done + 3


INTERRUPT_CHILD = """
import sys
import agents.runner.backends as backends
from scripts.cli import main
real, calls = backends.execute, [0]
def interrupted(spec, job):
    calls[0] += 1
    if calls[0] == 3:
        raise KeyboardInterrupt
    return real(spec, job)
backends.execute = interrupted
sys.exit(main(["bench", "--instances", "m3", "--limit", "5", "--out", sys.argv[1]]))
"""


def test_ctrl_c_keeps_finished_plans_and_exits_130(tmp_path: Path) -> None:
    """Ctrl-C during the third plan: two records kept, one line, exit 130.

    The KeyboardInterrupt is raised where a SIGINT surfaces, inside the running job, in a
    child process, so the test does not depend on how its launcher treats SIGINT (a
    background job may start with it ignored).
    """
    out = tmp_path / "bench.jsonl"
    proc = _spawn([sys.executable, "-c", INTERRUPT_CHILD, str(out)])
    _, err_bytes = proc.communicate(timeout=300)
    err = err_bytes.decode()
    assert proc.returncode == 130, err[-2000:]
    lines = [json.loads(x) for x in part_path(out).read_text().splitlines()]
    assert [r["index"] for r in lines] == [0, 1] and not out.exists()
    text = err.strip().splitlines()
    assert "interrupted after 2 of 5 jobs" in text[-1] and "--resume" in text[-1]
    assert sum("interrupted" in t for t in text) == 1 and "Traceback" not in err


def test_sigterm_stops_a_two_worker_bench_like_ctrl_c(tmp_path: Path) -> None:
    out = tmp_path / "bench.jsonl"
    proc = _spawn([sys.executable, "-m", "scripts.cli", "bench", "--instances", "m3",
                   "--workers", "2", "--out", str(out)])
    _wait_lines(part_path(out), 2, proc, timeout=300)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted after" in err.decode().splitlines()[-1]
    assert "Traceback" not in err.decode()
    assert len(read_records(part_path(out))) >= 2
