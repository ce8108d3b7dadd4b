"""``relopush hardware`` (dry run: the simulator as the car) and its typed errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from agents.car.ros_msgs import ros_available
from agents.evaluation import REQUIRED_FIELDS
from scripts.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_dry_run_writes_the_eval_record(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                        ) -> None:
    out = tmp_path / "hw" / "rec.json"
    rc = main(["hardware", "--env", "ReloPush-m3-v0", "--instances", "m3", "--index", "1",
               "--dry-run", "--out", str(out)])
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    record = json.loads(out.read_text())
    assert rc == 0 and record == printed and record["success"] is True
    assert list(record)[:len(REQUIRED_FIELDS)] == list(REQUIRED_FIELDS)
    assert record["fault"] is None and not list(out.parent.glob("*.part"))


@pytest.mark.parametrize("argv, message", [
    (["--policy", "sac:model.zip"], "model file not found"),
    (["--instances", "m3", "--index", "500"], "--index 500 outside"),
    (["--max-speed", "-1"], "CommandLimits.max_speed"),
])
def test_typed_errors_are_one_line_and_exit_2(argv: list[str], message: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["hardware", "--dry-run", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and message in err[0]
    assert err[0].startswith("relopush hardware: error:")


@pytest.mark.skipif(not ros_available(), reason="rospy not importable (.ci/install_ros.sh)")
def test_no_master_is_a_typed_error_not_a_hang(tmp_path: Path) -> None:
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9", ROS_HOME=str(tmp_path),
               PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-m", "scripts.cli", "hardware", "--instances", "m3"],
                         env=env, cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].startswith(
        "relopush hardware: error: car stopped: ROS master unreachable")
