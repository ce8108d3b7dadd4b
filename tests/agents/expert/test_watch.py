"""The closed loop's watch: bystanders, a coasting box, and a pushed box leaving the bumper."""

from __future__ import annotations

import numpy as np

from agents.expert.config import ExpertConfig
from agents.expert.execution import Run
from agents.expert.watch import BoxWatch, push_departure
from relopush_gym.sim.state import WorldState

CFG = ExpertConfig()
BOXES = np.array([[1.0, 1.0, 0.0], [2.0, 3.0, 0.0]])


def _world(boxes: np.ndarray, t: float = 0.0,
           robot: tuple[float, ...] = (0.5, 0.5, 0.0)) -> WorldState:
    return WorldState(t, np.array(robot), 0.0, 0.0, boxes)


def test_a_moved_bystander_is_seen_and_the_pushed_box_is_not() -> None:
    watch = BoxWatch(CFG)
    watch.reset(BOXES)
    moved = BOXES.copy()
    moved[1, 0] += 2 * CFG.bystander_tolerance
    assert watch.bystander(_world(moved), active=-1)
    assert not watch.bystander(_world(moved), active=1)
    turned = BOXES.copy()
    turned[0, 2] += 2 * CFG.yaw_tolerance
    assert watch.bystander(_world(turned), active=-1)
    watch.rebase(moved)
    assert not watch.bystander(_world(moved), active=-1)


def test_a_released_box_coasts_to_rest_without_counting_as_a_bystander() -> None:
    watch = BoxWatch(CFG)
    watch.reset(BOXES)
    watch.released(0, BOXES[0], t=0.0)
    boxes = BOXES.copy()
    for k in range(1, 6):  # slides 1 cm per step, then stops
        watch.remember(boxes)
        boxes = boxes.copy()
        boxes[0, 0] += 0.01 * (k < 5)
        assert not watch.bystander(_world(boxes, t=0.1 * k), active=-1)
    assert watch.expected[0, 0] == boxes[0, 0]
    # once at rest, a later shove is a bystander again
    watch.remember(boxes)
    shoved = boxes.copy()
    shoved[0, 0] += 0.1
    assert watch.bystander(_world(shoved, t=1.0), active=-1)


def test_moving_compares_with_the_last_remembered_step() -> None:
    watch = BoxWatch(CFG)
    watch.reset(BOXES)
    assert not watch.moving(BOXES)
    assert watch.moving(BOXES + [0.0, 2 * CFG.settle_step, 0.0])
    assert not watch.moving(np.zeros((3, 3)))  # another scene's shape: no verdict


def _push_run(contact: float) -> Run:
    poses = np.column_stack([np.linspace(0.0, 1.0, 11), np.zeros(11), np.zeros(11)])
    box = poses + [contact, 0.0, 0.0]
    return Run(poses, 1, None, box, True)


def test_push_departure_tells_contact_loss_drift_and_a_good_push() -> None:
    contact = 0.5
    run = _push_run(contact)
    on_bumper = np.array([[0.3 + contact, 0.0, 0.0]])
    assert push_departure(_world(on_bumper, robot=(0.3, 0, 0)), run, 3, 0, contact, CFG) == (
        None, 0.0)
    ahead = on_bumper + [2 * CFG.contact_gap, 0.0, 0.0]
    reason, err = push_departure(_world(ahead, robot=(0.3, 0, 0)), run, 3, 0, contact, CFG)
    assert reason == "contact" and 0.0 < err <= 2 * CFG.contact_gap
    # the whole scene slid sideways: the box is on the bumper but off its planned path
    side = on_bumper + [0.0, 2 * CFG.drift_tolerance, 0.0]
    reason, err = push_departure(_world(side, robot=(0.3, 2 * CFG.drift_tolerance, 0)), run, 3,
                                 0, contact, CFG)
    assert reason == "drift" and err > CFG.drift_tolerance
