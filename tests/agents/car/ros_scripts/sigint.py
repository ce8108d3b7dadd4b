"""Child process of test_car_ros.py: SIGINT while the runner drives MushrRos1Car.

A fake mocap feeds poses; the runner drives a constant-action policy; a timer sends SIGINT
to the main thread after 1 s. Prints one JSON line: the time from the signal to the first
zero on input/safety, and the latched fault.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from typing import Any

import numpy as np
import rospy

from agents.car import CarStateSource
from agents.car.mushr import MushrRos1Car
from agents.car.ros_msgs import ackermann_classes, pose_stamped_class
from agents.car.runner import Observer, run_on_car
from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.tasks.instances import load_instances, paper_instance_path


class Constant:
    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        return np.array([0.3, 0.0], dtype=np.float32), state


def main() -> None:
    # Ctrl-C on a foreground process: a child of a background job inherits SIGINT ignored,
    # and Python then installs no KeyboardInterrupt handler of its own
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rospy.init_node("relopush_sigint", anonymous=True, disable_signals=True)
    scenario = load_instances(paper_instance_path("m3"))[0]
    car = MushrRos1Car(scenario)
    cfg = car.config
    pose_cls, (stamped, _) = pose_stamped_class(), ackermann_classes()
    mocap = cfg.frame.to_mocap(np.vstack([scenario.robot, scenario.box_poses()]))
    pubs = [rospy.Publisher(t, pose_cls, queue_size=1)
            for t in [cfg.car_pose_topic, *cfg.box_topics(scenario)]]
    zeros: list[float] = []
    rospy.Subscriber(cfg.safety_topic, stamped, lambda m: zeros.append(time.monotonic()))
    rng = np.random.default_rng(0)

    def publish() -> None:
        while True:
            for pub, (x, y, yaw) in zip(pubs, (mocap + rng.normal(scale=1e-5, size=mocap.shape))
                                        .tolist(), strict=True):
                msg = pose_cls()
                msg.header.stamp = rospy.Time.now()
                msg.pose.position.x, msg.pose.position.y = x, y
                msg.pose.orientation.z, msg.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
                pub.publish(msg)
            time.sleep(1 / 120)

    threading.Thread(target=publish, daemon=True).start()
    car.wait_ready(10.0)
    source = CarStateSource(car, scenario, 0.1, GoalTolerance(0.1, 0.26))
    sent_at: list[float] = []
    # Ctrl-C reaches the main thread; raise_signal() from the timer thread would leave the
    # main thread asleep until its next control tick (up to one 0.1 s period late)
    main = threading.main_thread().ident
    assert main is not None
    threading.Timer(1.0, lambda: (sent_at.append(time.monotonic()),
                                  signal.pthread_kill(main, signal.SIGINT))).start()
    interrupted = False
    try:
        run_on_car(car, source, Constant(), Observer(EnvConfig(), scenario.goal_poses()), 30.0)
    except KeyboardInterrupt:
        interrupted = True
    fault = car.fault
    time.sleep(0.2)
    car.close()
    after = [z - sent_at[0] for z in zeros if z >= sent_at[0]]
    print(json.dumps({"interrupted": interrupted, "first_zero_s": after[0] if after else None,
                      "fault": None if fault is None else fault[0].name}))
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
