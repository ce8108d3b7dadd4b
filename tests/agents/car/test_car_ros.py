"""The MuSHR adapter against a real rosmaster on 127.0.0.1 (Debian's ROS 1 Python packages).

Every ROS node runs in its own subprocess (``rospy.init_node`` is once per process) on a
private master (a free, non-default port; ROS_HOME in the test's temp directory). Skipped,
with the reason, where rospy is not installed; CI installs it with ``.ci/install_ros.sh``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.car.ros_msgs import ros_available

# realtime: these measure wall-clock reactions (watchdog, 50 Hz streams), so `make test` runs
# them after the parallel suite, alone on the machine, not beside CPU-heavy tests.
pytestmark = [pytest.mark.realtime, pytest.mark.skipif(
    not ros_available(),
    reason="rospy/genpy/geometry_msgs not importable: run .ci/install_ros.sh <venv python>")]

ROOT = Path(__file__).resolve().parents[3]
SCRIPTS = Path(__file__).parent / "ros_scripts"


@pytest.fixture
def master(tmp_path: Path):
    from agents.car.loopback import LocalMaster

    with LocalMaster(tmp_path / "ros") as m:
        yield m


def _env(master) -> dict[str, str]:
    from agents.car.loopback import ros_environ

    env = ros_environ(master.port, master.home)
    env["PYTHONPATH"] = str(ROOT)
    return env


def test_ackermann_md5_equals_upstream() -> None:
    from agents.car.ros_msgs import (
        ACKERMANN_DRIVE_MD5,
        ACKERMANN_STAMPED_MD5,
        ackermann_classes,
        pose_stamped_class,
    )

    stamped, drive = ackermann_classes()
    assert stamped._md5sum == ACKERMANN_STAMPED_MD5 == "1fd5d7f58889cefd44d29f6653240d0c"
    assert drive._md5sum == ACKERMANN_DRIVE_MD5 == "3512e91b48d69674a0e86fadf1ea8231"
    assert stamped._type == "ackermann_msgs/AckermannDriveStamped"
    assert pose_stamped_class()._md5sum == "d3812c3cbc69362b77dc0b19b345f8f5"


def test_command_and_pose_round_trip(master) -> None:
    out = subprocess.run([sys.executable, str(SCRIPTS / "round_trip.py")], env=_env(master),
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["md5"] == "1fd5d7f58889cefd44d29f6653240d0c"
    truth = np.array(got["truth"])
    np.testing.assert_allclose(got["robot"], truth[0], atol=1e-4)  # mocap -> workspace
    np.testing.assert_allclose(got["boxes"], truth[1:], atol=1e-4)
    speed, steer = got["last"]
    assert speed == pytest.approx(0.4, abs=1e-6)  # float32 on the wire
    assert steer == pytest.approx(-0.25, abs=1e-6)
    assert got["fault"] is None  # armed the whole time


def test_sigint_while_driving_sends_zeros(master) -> None:
    out = subprocess.run([sys.executable, str(SCRIPTS / "sigint.py")], env=_env(master),
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["interrupted"] and got["fault"] == "SHUTDOWN"
    assert got["first_zero_s"] is not None and got["first_zero_s"] < 0.05


def test_watchdog_trials(tmp_path: Path) -> None:
    """Five trials of each fault (the 100-trial figures come from the benchmark script)."""
    out_json = tmp_path / "watchdog.json"
    out = subprocess.run([sys.executable, "-m", "scripts.cli", "hardware-bench", "--trials", "5",
                          "--json", str(out_json)], cwd=ROOT, capture_output=True, text=True,
                         timeout=180)
    assert out.returncode in (0, 1), out.stdout[-3000:] + out.stderr[-2000:]
    results = json.loads(out_json.read_text())
    from scripts.cli.hardware_bench_cmd import BOUNDS

    for name, (bound, reason, _) in BOUNDS.items():
        assert len(results[name]) == 5
        # Killing the master blocks this process briefly; on a loaded machine the fake
        # mocap can stall past 0.1 s then and STALE_POSE latches first (1 of 100 in the
        # docs' run). The car stops either way; every other fault must be named exactly.
        allowed = {reason, "STALE_POSE"} if name == "master_kill" else {reason}
        for latency, fault in results[name]:
            assert latency <= bound and fault in allowed, (name, latency, fault)


def _run_in_sim(index: int) -> dict:
    import gymnasium as gym

    from agents.evaluation import run_episode
    from agents.expert import ReloPushExpert, execution_planner, expert_config
    from relopush_gym.tasks.instances import load_instances, paper_instance_path

    env = gym.make("ReloPush-m3-v0")
    cfg = expert_config()
    expert = ReloPushExpert(env, execution_planner("relopush", cfg), cfg)
    scenario = load_instances(paper_instance_path("m3"))[index]
    return run_episode(env, expert, seed=0, options={"scenario": scenario}).metrics.to_json()


@pytest.mark.slow
def test_expert_drives_the_simulated_car_over_ros(master, tmp_path: Path) -> None:
    """The real path minus the car: sim-car node + hardware runner, each its own process."""
    index, env = 1, _env(master)
    scenario = ["--env", "ReloPush-m3-v0", "--instances", "m3", "--index", str(index)]
    node = subprocess.Popen([sys.executable, "-m", "scripts.cli", "sim-car", *scenario],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert node.stdout is not None
        assert "serving" in node.stdout.readline()
        record = tmp_path / "hw.json"
        # --pose-timeout 0.5: this test is about driving, not watchdog timing (measured by
        # test_watchdog_trials at the real 0.1 s); on a loaded 2-core CI machine a starved
        # process can miss 0.1 s of poses, which would correctly stop the car.
        run = subprocess.run([sys.executable, "-m", "scripts.cli", "hardware", *scenario,
                              "--out", str(record), "--max-time", "200", "--pose-timeout",
                              "0.5"], env=env, cwd=ROOT, capture_output=True, text=True,
                             timeout=400)
    finally:
        node.terminate()
        node.wait(timeout=20)
    got = json.loads(record.read_text())
    ref = _run_in_sim(index)
    assert got["fault"] is None, run.stderr[-3000:]
    assert got["success"] == ref["success"] is True
    assert run.returncode == 0
    np.testing.assert_allclose(got["final_position_errors_m"], ref["final_position_errors_m"],
                               atol=0.02)
    assert got["execution_time_s"] == pytest.approx(ref["execution_time_s"], rel=0.2)
