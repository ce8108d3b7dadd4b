"""Honest success, goal fitting, the learning ids, ego/pixel observations, shaping and faults."""

from __future__ import annotations

import logging

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401  (registers the ids)
from relopush_gym.envs.config import ConfigError
from relopush_gym.envs.state_source import EnvStateSource
from relopush_gym.rendering.render import Palette
from relopush_gym.sim.physics import PhysicsDivergence
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.instances import load_instances, paper_instance_path
from relopush_gym.tasks.push_geometry import push_footprints, push_is_feasible
from relopush_gym.tasks.scenario import Placement, Scenario, fit_goals

ZERO = np.zeros(2, dtype=np.float32)


def _scenario(box: tuple[float, float], goal: tuple[float, float],
              robot: tuple[float, float, float]) -> Scenario:
    return Scenario((Placement("b1", *box),), (Placement("d1", *goal),), (("b1", "d1"),), robot)


def test_goal_tolerance_is_the_envs_single_definition() -> None:
    env = gym.make("ReloPush-Push1-v0", position_tolerance=0.04, rest_speed=0.02)
    tol = EnvStateSource(env).goal_tolerance
    assert (tol.position, tol.rest_speed, tol.rest_yaw_rate) == (0.04, 0.02, 0.05)
    assert tol == env.unwrapped.config.goal_tolerance
    default = gym.make("ReloPush-m3-v0").unwrapped.config.goal_tolerance
    assert default.position == 0.05 and default.yaw == pytest.approx(np.radians(10.0))


def test_a_box_on_the_bumper_or_moving_does_not_count() -> None:
    # the box sits on its goal, 1 cm ahead of the bumper: driving on touches it
    env = gym.make("ReloPush-Push1-v0")
    s = _scenario((2.0, 2.0), (2.0, 2.0), (2.0 - 0.385, 2.0, 0.0))
    _, info = env.reset(options={"scenario": s})
    assert info["is_success"]  # at rest, clear of the car, on the goal
    _, _, terminated, _, info = env.step(np.array([0.15, 0.0], dtype=np.float32))
    while not info["car_box_contacts"][0]:
        _, _, terminated, _, info = env.step(np.array([0.15, 0.0], dtype=np.float32))
    assert info["boxes_in_tolerance"][0] and not info["is_success"] and not terminated
    assert not info["boxes_settled"][0]
    for _ in range(30):  # back off and let it settle: then it counts
        _, _, terminated, _, info = env.step(np.array([-0.3, 0.0], dtype=np.float32))
        if terminated:
            break
    assert terminated and info["is_success"]
    assert info["box_speeds"][0] < 0.01 and not info["car_box_contacts"][0]


def test_info_carries_per_box_errors_every_step() -> None:
    env = gym.make("ReloPush-m4-v0")
    _, info = env.reset(seed=0)
    for _ in range(3):
        assert info["box_position_errors"].shape == (4,)
        assert info["box_yaw_errors"].shape == (4,)
        *_, info = env.step(ZERO)


def test_n_boxes_on_a_paper_id_raises() -> None:
    with pytest.raises(ConfigError, match="n_boxes"):
        gym.make("ReloPush-m3-v0", n_boxes=2)
    with pytest.raises(ConfigError, match="n_boxes"):
        gym.make("ReloPush-Reach-v0", n_boxes=1)
    with pytest.raises(ConfigError):
        gym.make("ReloPush-Push1-v0", n_boxes=5)
    assert gym.make("ReloPush-Push1-v0", n_boxes=3).unwrapped.n_boxes == 3


def test_physics_divergence_truncates_and_reset_recovers(monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    env = gym.make("ReloPush-m3-v0")
    obs0, _ = env.reset(seed=4)
    world = env.unwrapped._world

    def boom() -> None:
        raise PhysicsDivergence("non-finite state (test)")

    monkeypatch.setattr(world, "state", boom)
    obs, reward, terminated, truncated, info = env.step(ZERO)
    assert truncated and not terminated and info["physics_diverged"] and reward == 0.0
    assert env.observation_space.contains(obs)
    with pytest.raises(gym.error.ResetNeeded):
        env.unwrapped.step(ZERO)
    obs1, info1 = env.reset(seed=4)
    assert (obs1 == obs0).all() and not info1["physics_diverged"]
    assert not env.step(ZERO)[3]


def test_render_without_a_mode_warns_and_returns_none() -> None:
    env = gym.make("ReloPush-m2-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None


def test_fit_goals_moves_the_corner_goal_only_as_far_as_the_car_needs(
        caplog: pytest.LogCaptureFixture) -> None:
    car, box, ws = CarSpec(), BoxSpec(), Workspace()
    s = load_instances(paper_instance_path("m2"))[0]
    with caplog.at_level(logging.INFO, logger="relopush_gym.tasks.scenario"):
        fitted = fit_goals(s)
    d1 = next(g for g in fitted.goals if g.name == "d1")
    assert "goal d1 moved" in caplog.text
    # one pushing heading fits 2 cm inside the walls; the goal went no further than needed
    near = sorted([d1.x, d1.y])
    assert near == pytest.approx([box.size / 2 + 0.02, car.half_width + 0.02], abs=1e-9)
    untouched = [g for g in fitted.goals if g.name != "d1"]
    assert untouched == [g for g in s.goals if g.name != "d1"]
    assert fit_goals(fitted) == fitted  # idempotent
    feet = [push_footprints(np.array([[d1.x + 0.375, d1.y, np.pi]]), car, box),
            push_footprints(np.array([[d1.x, d1.y + 0.375, -np.pi / 2]]), car, box)]
    assert any((f.min() >= 0.02 - 1e-9) for f in feet)
    del ws


def test_push_generator_draws_only_feasible_layouts() -> None:
    car, box, ws = CarSpec(), BoxSpec(), Workspace()
    assert push_is_feasible(np.array([1.0, 1.0, 0.0]), np.array([2.0, 1.05]), car, box, ws, 0.02)
    # 0.3 m beside a box 0.6 m ahead: no 1.55 m radius push reaches it
    assert not push_is_feasible(np.array([1.0, 1.0, 0.0]), np.array([1.6, 1.3]), car, box, ws,
                                0.02)
    env = gym.make("ReloPush-Push2-v0")
    for seed in range(10):
        env.reset(seed=seed)
        s = env.unwrapped.scenario
        b, g = s.box_poses(), s.goal_poses()
        d = np.hypot(*(g[:, :2] - b[:, :2]).T)
        assert ((d >= 0.5) & (d <= 1.5)).all()
        for i in range(2):
            others = np.vstack([b[1 - i], g[1 - i]])
            assert push_is_feasible(b[i], g[i, :2], car, box, ws, 0.02, obstacles=others)


def test_task_difficulty_kwargs() -> None:
    env = gym.make("ReloPush-Push1-v0", workspace_width=3.0, workspace_height=3.0,
                   goal_distance_min=0.9, goal_distance_max=1.0)
    env.reset(seed=1)
    s = env.unwrapped.scenario
    assert s.workspace == Workspace(3.0, 3.0)
    assert 0.9 <= np.hypot(*(s.goal_poses()[0, :2] - s.box_poses()[0, :2])) <= 1.0
    reach = gym.make("ReloPush-Reach-v0", goal_distance_min=1.0, goal_distance_max=1.2)
    reach.reset(seed=2)
    start = reach.unwrapped.world_state.robot
    assert 1.0 <= np.hypot(*(reach.unwrapped.target[:2] - start[:2])) <= 1.2
    assert gym.spec("ReloPush-Push1-v0").max_episode_steps <= 600


def test_reach_succeeds_at_rest_on_the_target() -> None:
    env = gym.make("ReloPush-Reach-v0", obs_mode="goal")
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    target = base.target
    # drive straight at a target placed 0.5 m ahead: move the target (a test hook)
    robot = base.world_state.robot
    ahead = robot + [0.5 * np.cos(robot[2]), 0.5 * np.sin(robot[2]), 0.0]
    base._target = ahead
    base._target_feat = relopush_gym.envs.reach_env.pose_goal(ahead, 1.0)
    info = {"is_success": False}
    for _ in range(60):
        err = np.hypot(*(base.world_state.robot[:2] - ahead[:2]))
        speed = 0.2 if err > 0.02 else 0.0
        obs, reward, terminated, _, info = env.step(np.array([speed, 0.0], dtype=np.float32))
        assert reward == base.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        if terminated:
            break
    assert info["is_success"] and info["target_position_error"] <= 0.05
    del target


@pytest.mark.parametrize("env_id,mode", [("ReloPush-m5-v0", "goal"),
                                         ("ReloPush-Push2-v0", "ego_goal"),
                                         ("ReloPush-Reach-v0", "goal"),
                                         ("ReloPush-Reach-v0", "ego_goal")])
def test_compute_reward_equals_step_reward_on_random_batches(env_id: str, mode: str) -> None:
    env = gym.make(env_id, obs_mode=mode)
    rng = np.random.default_rng(0)
    ach, des, rew = [], [], []
    for seed in range(3):
        env.reset(seed=seed)
        for _ in range(60):
            obs, reward, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            ach.append(obs["achieved_goal"])
            des.append(obs["desired_goal"])
            rew.append(reward)
            if term or trunc:
                break
    batch = env.unwrapped.compute_reward(np.array(ach), np.array(des), [{}] * len(ach))
    assert (batch == np.array(rew)).all()
    order = rng.permutation(len(ach))  # relabelled: any achieved goal against any desired
    mixed = env.unwrapped.compute_reward(np.array(ach), np.array(ach)[order], None)
    single = [env.unwrapped.compute_reward(a, d, {}) for a, d in zip(ach, np.array(ach)[order],
                                                                    strict=True)]
    assert (mixed == np.array(single)).all()


def test_shaping_is_potential_based() -> None:
    """Summed shaping terms telescope: sum gamma^t F_t = gamma^T Phi(s_T) - Phi(s_0)."""
    env = gym.make("ReloPush-Push1-v0", discount=0.9)
    env.reset(seed=3)
    base = env.unwrapped
    phi0 = sum(base._scorer.potentials)
    total, gamma = 0.0, 1.0
    rng = np.random.default_rng(1)
    for _ in range(50):
        *_, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        total += gamma * (info["reward_progress"] + info["reward_approach"])
        gamma *= 0.9
    assert total == pytest.approx(gamma * sum(base._scorer.potentials) - phi0, abs=1e-9)


def test_ego_features_are_car_relative() -> None:
    env = gym.make("ReloPush-Push1-v0", obs_mode="ego")
    s = _scenario((2.0, 2.0), (2.0, 3.0), (2.0, 1.0, np.pi / 2))
    obs, _ = env.reset(options={"scenario": s})
    assert env.observation_space.contains(obs)
    scale = np.hypot(4.0, 5.2) + 0.4
    box, goal, rel = obs[6:10], obs[10:14], obs[14:18]
    assert box[:2] == pytest.approx([1.0 / scale, 0.0], abs=1e-6)  # 1 m straight ahead
    assert goal[:2] == pytest.approx([2.0 / scale, 0.0], abs=1e-6)
    assert rel[:2] == pytest.approx([1.0 / scale, 0.0], abs=1e-6)
    assert obs[18] == 0.0  # no contact


def test_pixels_give_each_pair_its_colour_and_crop_on_the_car() -> None:
    env = gym.make("ReloPush-m3-v0", obs_mode="pixels", pixel_scale=40.0)
    img, _ = env.reset(seed=0)
    for i in range(3):
        assert (img == Palette().pair(i)).all(axis=-1).sum() > 10
    crop = gym.make("ReloPush-m3-v0", obs_mode="pixels", pixel_scale=50.0, pixel_crop=2.0,
                    pixel_proprio=True)
    obs, _ = crop.reset(seed=0)
    assert obs["pixels"].shape == (100, 100, 3) and obs["proprio"].shape == (6,)
    centre = obs["pixels"][45:55, 45:55].reshape(-1, 3)
    assert (centre == Palette().car).all(axis=-1).any()  # the car is in the middle


def test_crop_pads_outside_the_room_with_the_wall_colour() -> None:
    from relopush_gym.rendering.render import crop_around

    frame = np.full((10, 20, 3), 7, dtype=np.uint8)  # a 2 x 1 m room at 10 px/m
    out = crop_around(frame, np.array([0.0, 0.0]), 1.0, 10.0, 1.0, (1, 2, 3))
    assert out.shape == (10, 10, 3)
    assert (out[:5, 5:] == 7).all()  # the room's bottom-left corner, up and to the right
    assert (out[:, :5] == [1, 2, 3]).all() and (out[5:] == [1, 2, 3]).all()


def test_no_pushing_pose_fits_a_too_small_room() -> None:
    from relopush_gym.tasks.push_geometry import arrival_shift

    shift, heading = arrival_shift(np.array([0.2, 0.2, 0.0]), CarSpec(), BoxSpec(),
                                   Workspace(0.4, 0.4), 0.02)
    assert np.isnan(shift).all() and np.isnan(heading)
    with pytest.raises(ValueError):  # the generator gives up with a clear error
        gym.make("ReloPush-Push1-v0", workspace_width=1.0, workspace_height=1.0,
                 max_generation_tries=5).reset(seed=0)
