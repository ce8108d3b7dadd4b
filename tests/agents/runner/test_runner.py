"""The runner on the fast ``echo`` task: records, resume, interrupts, torn lines, errors."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from agents.runner import Job, OutputError, RunInterrupted, check_out_path, read_records, run_jobs
from agents.runner.output import part_path


def _jobs(n: int, **settings: Any) -> list[Job]:
    return [Job("echo", {"sleep_s": 0.0, **settings}, k, 100 + k) for k in range(n)]


def test_records_describe_themselves_and_come_back_in_job_order(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    s = run_jobs(_jobs(4), out, workers=2)
    assert s.complete and s.n_ran == 4 and s.n_resumed == 0 and s.out == out
    assert not part_path(out).exists()
    lines = read_records(out)
    assert sorted(r["index"] for r in lines) == [0, 1, 2, 3]
    assert [r["index"] for r in s.records] == [0, 1, 2, 3]
    r = s.records[2]
    assert r["value"] == 4 and r["seed"] == 102 and r["seed_seen"] == 102
    assert r["kind"] == "echo" and r["settings"] == {"sleep_s": 0.0}
    assert r["version"] and "git_commit" in r and r["failure_reason"] is None
    assert set(r["machine"]) >= {"cpu", "cores", "loadavg", "host"}
    assert r["machine"]["cores"] >= 1 and len(r["machine"]["loadavg"]) == 3


def test_a_failing_or_raising_task_is_a_failed_record_not_a_crash(tmp_path: Path) -> None:
    jobs = [Job("echo", {"fail": True}, 0), Job("echo", {"raise": True}, 1), Job("echo", {}, 2)]
    s = run_jobs(jobs, tmp_path / "r.jsonl")
    reasons = [r["failure_reason"] for r in s.records]
    assert reasons[0] == "asked_to_fail" and reasons[2] is None
    assert reasons[1].startswith("error: RuntimeError: asked to raise on job 1")
    assert "Traceback" in s.records[1]["error_traceback"] and s.n_failed == 2


def test_resume_skips_finished_jobs_and_force_replaces(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    first = run_jobs(_jobs(3), out)
    with pytest.raises(OutputError, match="exists; pass --resume"):
        run_jobs(_jobs(5), out)
    s = run_jobs(_jobs(5), out, resume=True)
    assert (s.n_resumed, s.n_ran, s.complete) == (3, 2, True)
    assert [r["finished_utc"] for r in s.records[:3]] == [r["finished_utc"] for r in first.records]
    assert len(read_records(out)) == 5
    s = run_jobs(_jobs(2), out, force=True)
    assert s.n_ran == 2 and len(read_records(out)) == 2


def test_resume_refuses_records_of_other_settings(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    run_jobs(_jobs(2), out)
    with pytest.raises(OutputError, match="2 record\\(s\\) .* other jobs"):
        run_jobs(_jobs(2, sleep_s=0.001), out, resume=True)
    assert len(read_records(out)) == 2


def test_interrupt_keeps_finished_records_in_the_part_file(tmp_path: Path) -> None:
    out, seen = tmp_path / "r.jsonl", []

    def on_record(rec: dict[str, Any]) -> None:
        seen.append(rec)
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(RunInterrupted, match="3 of 6") as e:
        run_jobs(_jobs(6), out, on_record=on_record)
    assert not out.exists() and e.value.summary.out == part_path(out)
    assert [r["index"] for r in read_records(part_path(out))] == [0, 1, 2]
    s = run_jobs(_jobs(6), out, resume=True)
    assert (s.n_resumed, s.n_ran) == (3, 3) and out.exists() and not part_path(out).exists()


def test_interrupt_stops_a_process_pool(tmp_path: Path) -> None:
    out, seen = tmp_path / "r.jsonl", []

    def on_record(rec: dict[str, Any]) -> None:
        seen.append(rec)
        raise KeyboardInterrupt

    with pytest.raises(RunInterrupted):
        run_jobs(_jobs(8, sleep_s=0.05), out, workers=2, on_record=on_record)
    assert len(read_records(part_path(out))) == 1


def test_a_torn_last_line_is_skipped_on_resume(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    run_jobs(_jobs(2), out)
    os.replace(out, part_path(out))
    with open(part_path(out), "a", encoding="utf-8") as f:
        f.write('{"kind": "echo", "key": "tor')
    s = run_jobs(_jobs(3), out, resume=True)
    assert (s.n_resumed, s.n_ran) == (2, 1)
    assert all(json.loads(x) for x in out.read_text().splitlines())


@pytest.mark.parametrize(("make", "message"), [
    (lambda d: d, "is a directory"),
    (lambda d: Path("/dev/null"), "not a regular file"),
    (lambda d: Path("/dev/full"), "not a regular file"),
    (lambda d: d / "file.txt" / "out.jsonl", "not a directory"),
    (lambda d: d / "", "is a directory"),
])
def test_out_path_checks(tmp_path: Path, make: Any, message: str) -> None:
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(OutputError, match=message):
        check_out_path(make(tmp_path), force=True)


def test_out_path_refuses_an_existing_part_file_and_both_flags(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    part_path(out).write_text("")
    with pytest.raises(OutputError, match="partial file"):
        check_out_path(out)
    with pytest.raises(OutputError, match="exclude each other"):
        check_out_path(out, resume=True, force=True)
    assert check_out_path(tmp_path / "new" / "deeper" / "r.jsonl") == \
        tmp_path / "new" / "deeper" / "r.jsonl"


def test_bad_job_lists_and_worker_counts_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    with pytest.raises(ValueError, match="no jobs"):
        run_jobs([], out)
    with pytest.raises(ValueError, match="duplicate"):
        run_jobs(_jobs(1) + _jobs(1), out)
    for workers in (0, -1, 1000):
        with pytest.raises(ValueError, match="--workers must be in 1"):
            run_jobs(_jobs(1), out, workers=workers)
    with pytest.raises(Exception, match="unknown task kind"):
        run_jobs([Job("nope", {}, 0)], out)
    assert not out.exists() and not part_path(out).exists()
