"""Child process of test_car_ros.py: one ROS node, a command and a pose round trip.

Publishes a mocap pose for the car and each box, lets MushrRos1Car arm on them, sends one
command and listens for it on the navigation topic. Prints one JSON line.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np
import rospy

from agents.car.mushr import MushrRos1Car
from agents.car.mushr_config import MushrConfig
from agents.car.ros_msgs import ackermann_classes, pose_stamped_class
from relopush_gym.sim.state import DriveCommand
from relopush_gym.tasks.instances import load_instances, paper_instance_path


def main() -> None:
    rospy.init_node("relopush_round_trip", anonymous=True, disable_signals=True)
    scenario = load_instances(paper_instance_path("m3"))[0]
    cfg = MushrConfig()
    stamped, _ = ackermann_classes()
    pose_cls = pose_stamped_class()
    truth = np.vstack([[1.0, 2.0, 0.5], scenario.box_poses()])
    mocap = cfg.frame.to_mocap(truth)
    pubs = [rospy.Publisher(t, pose_cls, queue_size=1)
            for t in [cfg.car_pose_topic, *cfg.box_topics(scenario)]]
    got: list[tuple[float, float]] = []
    rospy.Subscriber(cfg.command_topic, stamped,
                     lambda m: got.append((m.drive.speed, m.drive.steering_angle)))
    stop = threading.Event()

    rng = np.random.default_rng(0)

    def publish() -> None:  # 0.01 mm noise, as mocap: a bit-identical pose means frozen
        while not stop.is_set():
            noisy = mocap + rng.normal(scale=1e-5, size=mocap.shape)
            for pub, (x, y, yaw) in zip(pubs, noisy.tolist(), strict=True):
                msg = pose_cls()
                msg.header.stamp = rospy.Time.now()
                msg.pose.position.x, msg.pose.position.y = x, y
                msg.pose.orientation.z, msg.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
                pub.publish(msg)
            time.sleep(1 / 120)

    threading.Thread(target=publish, daemon=True).start()
    car = MushrRos1Car(scenario, cfg)
    car.wait_ready(timeout=10.0)
    state = car.read_state()
    start = time.monotonic()
    while time.monotonic() - start < 10.0 and not any(s > 0.39 for s, _ in got):
        car.send(DriveCommand(0.4, -0.25))
        time.sleep(0.05)
    print(json.dumps({"robot": state.robot.tolist(), "boxes": state.boxes.tolist(),
                      "truth": truth.tolist(), "last": got[-1] if got else None,
                      "n_commands": len(got), "md5": stamped._md5sum,
                      "fault": None if car.fault is None else car.fault[0].name}))
    stop.set()
    car.close()
    rospy.signal_shutdown("done")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
