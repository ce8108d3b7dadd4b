"""``relopush hardware-bench``: watchdog fault-to-zero times over a real rosmaster on loopback.

Example (writes the figures into docs/hardware.md between its bench markers)::

    relopush hardware-bench --trials 100 --docs docs/hardware.md --json out/watchdog.json

Starts a private ``rosmaster`` on 127.0.0.1 (a free port, ROS_HOME in a temp directory),
becomes one ROS node and runs each fault-injection trial of
:mod:`agents.car.watchdog_trials` ``--trials`` times. Needs Debian's ROS 1 Python
packages (``.ci/install_ros.sh``).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from relopush_gym.files import write_text
from scripts.cli.eval_cmd import machine

#: Trial -> (pass bound [s], expected fault, what the trial checks).
BOUNDS = {
    "command_loss": (0.25, "COMMAND_TIMEOUT", "first zero within 0.25 s"),
    "pose_loss": (0.15, "STALE_POSE", "within 0.15 s"),
    "frozen_pose": (0.15, "FROZEN_POSE", "10 identical frames: within 0.15 s"),
    "pose_jump": (0.15, "POSE_JUMP", "0.5 m jump: within 0.15 s"),
    "master_kill": (1.0, "MASTER_LOST", "within 1 s"),
    "nan_command": (0.02, "NAN_COMMAND", "immediate (before the next 50 Hz tick)"),
    "geofence": (0.02, "GEOFENCE", "immediate (before the next 50 Hz tick)"),
}
START, END = "<!-- watchdog-bench:start -->", "<!-- watchdog-bench:end -->"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush hardware-bench``."""
    parser.add_argument("--trials", type=int, default=100, help="trials per fault")
    parser.add_argument("--only", nargs="*", choices=list(BOUNDS), default=None,
                        help="run only these faults")
    parser.add_argument("--json", type=Path, default=None, help="write all latencies here")
    parser.add_argument("--docs", type=Path, default=None,
                        help="replace the figures block of this markdown file")


def _run(trials: int, names: list[str], home: Path) -> dict[str, list[tuple[float, str]]]:
    from agents.car.loopback import LocalMaster, ros_environ

    master = LocalMaster(home).start()
    os.environ.update(ros_environ(master.port, home))
    import rospy

    from agents.car.watchdog_trials import TrialRig
    from relopush_gym.tasks.instances import load_instances, resolve_instance_file

    rospy.init_node("relopush_watchdog_bench", anonymous=True, disable_signals=True)
    rig = TrialRig(load_instances(resolve_instance_file("m3"))[0], master)
    out: dict[str, list[tuple[float, str]]] = {n: [] for n in names}
    try:
        with tqdm(total=trials * len(names), unit="trial") as bar:
            for name in names:
                for _ in range(trials):
                    out[name].append(rig.run(name))
                    bar.update(1)
    finally:
        rig.close()
        rospy.signal_shutdown("bench done")
        master.kill()
    return out


def table(results: dict[str, list[tuple[float, str]]]) -> str:
    """The markdown table of the results."""
    rows = ["| fault | trials | min / median / p95 / max [s] | within bound | right reason |",
            "|---|---|---|---|---|"]
    for name, got in results.items():
        bound, reason, ask = BOUNDS[name]
        lat = np.array([g[0] for g in got])
        ok = int((lat <= bound).sum())
        right = sum(g[1] == reason for g in got)
        q = np.percentile(lat, [0, 50, 95, 100])
        rows.append(f"| {name} ({ask}) | {len(got)} | {' / '.join(f'{v:.3f}' for v in q)} | "
                    f"{ok}/{len(got)} (<= {bound} s) | {right}/{len(got)} {reason} |")
    return "\n".join(rows)


def _write_docs(path: Path, text: str) -> None:
    doc = path.read_text("utf-8")
    if START not in doc or END not in doc:
        raise SystemExit(f"relopush: {path} has no {START} ... {END} block")
    head, rest = doc.split(START, 1)
    new = f"{head}{START}\n{text}\n{END}{rest.split(END, 1)[1]}"
    write_text(path, new)


def main(args: argparse.Namespace) -> int:
    """Run the trials, print the table; exit 1 if any trial missed its bound."""
    from agents.car.ros_msgs import require_ros

    require_ros()
    names = args.only or list(BOUNDS)
    with tempfile.TemporaryDirectory(prefix="relopush-ros-") as home:
        start = time.perf_counter()
        results = _run(args.trials, names, Path(home))
        took = time.perf_counter() - start
    text = (f"{table(results)}\n\nMeasured by `relopush hardware-bench --trials {args.trials}` "
            f"in {took:.0f} s on {machine()} (at the end).")
    print(text)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({k: [list(g) for g in v] for k, v in results.items()}))
    if args.docs is not None:
        _write_docs(args.docs, text)
    missed = [n for n, got in results.items()
              if any(g[0] > BOUNDS[n][0] or g[1] != BOUNDS[n][1] for g in got)]
    return 1 if missed else 0
