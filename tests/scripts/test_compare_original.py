"""``scripts.experiments.compare_original`` without the C++ binary or a rosmaster: usage errors, the
timing-line parser, the statistics, the output file and the interleaving."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from scripts.experiments import compare_original as C
from scripts.experiments import compare_summary as S
from scripts.experiments import original_cpp as O

SAMPLE = ("[ INFO] [1766535548.1]: planning...\n"
          "RELOPUSH_TIMING success=1 allplan_us=115980 wall_us=115978 proc_cpu_us=114448 "
          "thread_cpu_us=114327\n"
          "All-planning: 115980 us\n")


@pytest.fixture
def no_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if anything would start a master, a process or our planner."""
    def forbidden(*_: Any, **__: Any) -> Any:
        raise AssertionError("started something before the usage checks")

    monkeypatch.setattr(C, "start_master", forbidden)
    monkeypatch.setattr(O, "master_up", forbidden)
    monkeypatch.setattr(C.subprocess, "Popen", forbidden)
    monkeypatch.setattr(C, "OurSide", forbidden)


@pytest.fixture
def exe(tmp_path: Path) -> Path:
    p = tmp_path / "reloPush"
    p.write_text("#!/bin/sh\nexit 0\n")
    p.chmod(0o755)
    return p


def _plain_file(folder: Path) -> Path:
    (folder / "plain").write_text("not a program\n")
    return folder / "plain"


def _main(argv: list[str]) -> int:
    try:
        return C.main(argv)
    except SystemExit as e:
        assert isinstance(e.code, int)
        return e.code


def _argv(binary: Path, tmp_path: Path, *extra: str) -> list[str]:
    return ["--binary", str(binary), "--cwd", str(tmp_path), "--out",
            str(tmp_path / "out.jsonl"), *extra]


@pytest.mark.parametrize("make, extra, words", [
    (lambda p: p / "missing", (), ["--binary", "missing", "does not exist"]),
    (_plain_file, (), ["--binary", "plain", "not executable"]),
    (None, ("--files", "m3,m7"), ["--files", "unknown file 'm7'", "m8"]),
    (None, ("--n", "0"), ["--n", "must be >= 1, got 0"]),
    (None, ("--start", "99", "--n", "2"), ["--start 99 --n 2", "100 instances of m3"]),
])
def test_usage_errors_exit_2_before_anything_starts(
        make: Any, extra: tuple[str, ...], words: list[str], exe: Path, tmp_path: Path,
        no_run: None, capsys: pytest.CaptureFixture[str]) -> None:
    binary = exe if make is None else make(tmp_path)
    assert _main(_argv(binary, tmp_path, "--files", "m3", *extra)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "out.jsonl.part").exists()


def test_parse_timing_reads_the_line_in_ms() -> None:
    assert O.parse_timing(SAMPLE) == {"success": True, "wall_ms": 115.978, "cpu_ms": 114.448,
                                      "thread_cpu_ms": 114.327, "allplan_ms": 115.98}
    fail = O.parse_timing("RELOPUSH_TIMING success=0 allplan_us=7 wall_us=8 proc_cpu_us=9 "
                          "thread_cpu_us=-1")
    assert fail is not None and fail["success"] is False and fail["thread_cpu_ms"] == -0.001


def test_parse_timing_reads_the_visualisation_time_when_printed() -> None:
    line = SAMPLE.replace("thread_cpu_us=114327", "thread_cpu_us=114327 draw_wall_us=171 "
                          "draw_cpu_us=158")
    rec = O.parse_timing(line)
    assert rec is not None and rec["draw_cpu_ms"] == 0.158 and rec["draw_wall_ms"] == 0.171
    assert rec["cpu_ms"] == 114.448


@pytest.mark.parametrize("text", ["", "Segmentation fault\n", "RELOPUSH_TIMING success=1\n"])
def test_parse_timing_without_the_line_is_none(text: str) -> None:
    assert O.parse_timing(text) is None


def _pair(name: str, i: int, cpp: tuple[bool, float | None], ours: tuple[bool, float]
          ) -> dict[str, Any]:
    return {"file": name, "i": i, "order": "cpp_first" if i % 2 == 0 else "ours_first",
            "cpp": {"success": cpp[0], "cpu_ms": cpp[1], "rc": 0,
                    "wall_ms": None if cpp[1] is None else cpp[1] + 1.0},
            "ours": {"success": ours[0], "cpu_ms": ours[1], "wall_ms": ours[1] + 1.0,
                     "valid": ours[0]}}


PAIRS = [_pair("m3", 0, (True, 100.0), (True, 10.0)),
         _pair("m3", 1, (False, 300.0), (True, 20.0)),
         _pair("m3", 2, (True, 200.0), (False, 30.0)),
         _pair("m3", 3, (False, None), (True, 20.0))]


def test_summary_statistics_of_hand_made_records() -> None:
    row = S.summarize_file("m3", PAIRS)
    assert row["n"] == 4 and row["cpp_missing"] == 1
    assert (row["cpp_succ_pct"], row["ours_succ_pct"], row["ours_valid_pct"]) == (50, 75, 75)
    mean, p95, mx = row["cpp_cpu_ms"]  # over 100, 300, 200 (the missing one is left out)
    assert (mean, mx) == (200.0, 300.0) and p95 == pytest.approx(290.0)
    assert row["ours_cpu_ms"] == (20.0, pytest.approx(28.5), 30.0)
    assert row["cpp_wall_ms"][0] == 201.0 and row["ours_wall_ms"][0] == 21.0
    assert row["ratio_cpu_ms"] == 10.0 and row["ratio_wall_ms"] == pytest.approx(201 / 21)
    assert row["cpp_cpu_ms_succ_mean"] == 150.0  # C++ successes: 100, 200
    assert row["ours_cpu_ms_succ_mean"] == pytest.approx(50 / 3)  # ours: 10, 20, 20


def test_stats_and_ratio_without_values_are_nan() -> None:
    assert all(math.isnan(x) for x in S.stats([None, None]))
    row = S.summarize_file("m8", [_pair("m8", 0, (False, None), (False, 0.0))])
    assert math.isnan(row["ratio_cpu_ms"]) and math.isnan(row["cpp_cpu_ms_succ_mean"])
    table = "\n".join(S.format_table([row]))
    assert "m8" in table and "nan" in table
    assert "1 C++ runs without timing" in S.format_row(row)


def test_printed_lines() -> None:
    rows = [S.summarize_file("m3", PAIRS)]
    assert S.format_pair(PAIRS[0]).startswith("m3  0 cpp_first  cpp OK ")
    assert "no timing line, rc 0" in S.format_pair(PAIRS[3])
    assert "ratio 10.0x" in S.format_row(rows[0])
    table = S.format_table(rows)
    assert table[0].startswith("all 4 instances per file")
    assert "200/290/300" in table[3] and "20.0/28.5/30.0" in table[3] and "10.0x" in table[3]
    assert table[-1].startswith("m3   CPU 150.0 / 16.7 (9.0x)")


def test_pairs_alternate_which_side_runs_first() -> None:
    calls: list[str] = []

    def side(tag: str) -> C.Side:
        def run(name: str, i: int) -> dict[str, Any]:
            calls.append(f"{tag}{i}")
            return {"success": True}
        return run

    recs = [C.run_pair(side("c"), side("o"), "m4", i) for i in (0, 1, 2)]
    assert calls == ["c0", "o0", "o1", "c1", "c2", "o2"]
    assert [r["order"] for r in recs] == ["cpp_first", "ours_first", "cpp_first"]
    assert recs[1]["instance_file"] == "data_4o.txt" and len(recs[1]["loadavg"]) == 3


def test_log_keeps_a_part_file_until_commit(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sub" / "r.jsonl"
    log = C.JsonlLog(out)
    log.write({"type": "meta", "x": (1.0, math.nan)})
    part = out.with_name("r.jsonl.part")
    assert json.loads(part.read_text()) == {"type": "meta", "x": [1.0, None]}  # strict JSON
    assert not out.exists()
    log.commit()
    log.close()  # after a commit: nothing left to keep
    assert not part.exists() and out.read_text().count("\n") == 1
    assert capsys.readouterr().err == ""

    crashed = C.JsonlLog(tmp_path / "c.jsonl")
    crashed.write({"type": "pair"})
    crashed.close()
    assert (tmp_path / "c.jsonl.part").read_text() == '{"type": "pair"}\n'
    assert not (tmp_path / "c.jsonl").exists()
    assert "c.jsonl.part" in capsys.readouterr().err


def test_master_is_stopped_when_the_run_fails(exe: Path, tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    stopped: list[object] = []
    master = object()
    monkeypatch.setattr(C, "start_master", lambda port, env: master)
    monkeypatch.setattr(C, "stop_master", stopped.append)

    def boom(*_: Any) -> list[dict[str, Any]]:
        raise RuntimeError("C++ side broke")

    monkeypatch.setattr(C, "run", boom)
    assert _main(_argv(exe, tmp_path, "--files", "m3", "--n", "1")) == 1
    assert stopped == [master]
    err = capsys.readouterr().err
    assert "C++ side broke" in err and "out.jsonl.part" in err
