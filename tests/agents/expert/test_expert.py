"""The ReloPush expert in physics: solves m3, recovers from a disturbance, is an SB3 policy."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401  (registers the envs)
from agents import ExpertConfig, ReloPushExpert
from agents.expert.execution import drift_from_path, retreat_poses, runs_of
from planners.plan import Segment, SegmentKind
from relopush_gym.geometry import to_world
from relopush_gym.tasks.scenario import Placement, Scenario


def run_until_done(env: gym.Env, expert: ReloPushExpert, seed: int,
                   hook: Any = None) -> dict[str, Any]:
    obs, info = env.reset(seed=seed)
    first = True
    for step in range(env.spec.max_episode_steps if env.spec else 5000):
        action, _ = expert.predict(obs, episode_start=np.array([first]))
        first = False
        assert action.shape == (2,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)
        if hook is not None:
            hook(env, expert, step)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated or expert.failed:
            break
    return info


def test_expert_solves_m3_in_physics() -> None:
    env = gym.make("ReloPush-m3-v0")
    expert = ReloPushExpert(env)
    info = run_until_done(env, expert, seed=0)
    assert info["is_success"]
    assert expert.plan is not None and not expert.failed
    assert expert.stats.n_contact_losses == 0
    assert expert.stats.planning_time_s > 0.0
    assert info["box_position_errors"].max() <= env.unwrapped.config.position_tolerance


def _knock_box_off_bumper(env: gym.Env, expert: ReloPushExpert, step: int) -> None:
    """Halfway through the first delivery, move the pushed box off the bumper (to the side)."""
    base = env.unwrapped
    runs = expert.controllers[0]._runs
    run = runs[0] if runs else None
    if getattr(env, "_knocked", False) or run is None or not run.pushing:
        return
    if run.segment is None or run.segment.kind is not SegmentKind.DELIVER:
        return
    tracker = expert.controllers[0]._tracker
    assert tracker is not None
    if tracker.index < len(run.poses) // 2:
        return
    world = base.world_state
    index = [b.name for b in base.scenario.boxes].index(run.segment.box)
    xy = to_world(world.robot, [[0.48, 0.16]])[0, 0]
    base.displace_box(index, np.array([xy[0], xy[1], world.boxes[index, 2]]))
    env._knocked = True  # type: ignore[attr-defined]


def test_disturbed_box_triggers_replan_and_episode_still_succeeds() -> None:
    env = gym.make("ReloPush-m3-v0")
    expert = ReloPushExpert(env)
    info = run_until_done(env, expert, seed=0, hook=_knock_box_off_bumper)
    assert getattr(env, "_knocked", False), "the disturbance never happened"
    assert expert.stats.n_replans >= 1
    assert expert.stats.n_contact_losses >= 1
    assert expert.stats.replan_reasons[0] == "contact"
    assert info["is_success"]


def test_predict_works_with_sb3_evaluate_policy() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    vec = DummyVecEnv([lambda: gym.make("ReloPush-m3-v0")])
    vec.seed(3)
    expert = ReloPushExpert(vec)
    successes: list[bool] = []

    def callback(local: dict[str, Any], _: dict[str, Any]) -> None:
        if local["done"]:
            successes.append(bool(local["info"]["is_success"]))

    rewards, lengths = evaluate_policy(expert, vec, n_eval_episodes=2, warn=False,
                                       return_episode_rewards=True, callback=callback)
    assert successes == [True, True]
    assert len(lengths) == 2 and all(0 < n < 2000 for n in lengths)
    obs = vec.reset()
    action, state = expert.predict(obs, episode_start=np.array([True]))
    assert action.shape == (1, 2) and state is None


@pytest.mark.parametrize("vec_cls", ["dummy", "subproc"])
def test_expert_drives_every_env_of_a_vecenv(vec_cls: str) -> None:
    """One controller per env index: evaluate_policy on 4 envs solves every episode."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [lambda: gym.make("relopush_gym:ReloPush-m3-v0")] * (4 if vec_cls == "dummy" else 2)
    vec = DummyVecEnv(fns) if vec_cls == "dummy" else SubprocVecEnv(fns, "spawn")
    try:
        vec.seed(11)
        expert = ReloPushExpert(vec)
        assert len(expert.controllers) == vec.num_envs
        successes: list[bool] = []

        def callback(local: dict[str, Any], _: dict[str, Any]) -> None:
            if local["done"]:
                successes.append(bool(local["info"]["is_success"]))

        n = 2 * vec.num_envs
        rewards, lengths = evaluate_policy(expert, vec, n_eval_episodes=n, warn=False,
                                           return_episode_rewards=True, callback=callback)
        assert len(lengths) == n and successes == [True] * n
        action, _ = expert.predict(vec.reset(), episode_start=np.ones(vec.num_envs, bool))
        assert action.shape == (vec.num_envs, 2)
    finally:
        vec.close()


def test_expert_reads_a_state_source_without_an_env() -> None:
    """The hardware path: the expert drives from a StateSource, actions unbatched (2,)."""
    from relopush_gym.envs.state_source import EnvStateSource

    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=0)
    by_env, by_source = ReloPushExpert(env), ReloPushExpert(source=EnvStateSource(env))
    for _ in range(30):
        a, b = by_env.act(), by_source.act()
        np.testing.assert_array_equal(a, b)
        env.step(a)
    with pytest.raises(ValueError, match="exactly one"):
        ReloPushExpert()


def test_failed_plan_makes_the_expert_stop() -> None:
    class Failing:
        def plan(self, scenario: Scenario, time_budget_s: float = 1.0) -> Any:
            from planners.plan import FailureReason, PlanFailure

            return PlanFailure(FailureReason.NO_SOLUTION, "test double", 0.01)

    env = gym.make("ReloPush-m3-v0")
    obs, _ = env.reset(seed=1)
    expert = ReloPushExpert(env, Failing())
    action, _ = expert.predict(obs, episode_start=np.array([True]))
    assert expert.failed and np.all(action == 0.0)
    assert expert.stats.planning_time_s == pytest.approx(0.01)


def _straight_segment(kind: SegmentKind, x0: float, x1: float, pushing: bool,
                      direction: np.ndarray | None = None) -> Segment:
    x = np.linspace(x0, x1, 11)
    path = np.stack([x, np.full_like(x, 1.0), np.zeros_like(x)], 1)
    box = path + [0.375, 0, 0] if pushing else None
    d = np.ones(11, dtype=np.int8) if direction is None else direction
    return Segment(kind, "b1", path, d, pushing, box)


def test_runs_of_splits_a_segment_at_cusps() -> None:
    d = np.array([1] * 5 + [-1] * 6, dtype=np.int8)
    x = np.r_[np.linspace(0.5, 1.0, 6), np.linspace(0.9, 0.5, 5)]
    path = np.stack([x, np.ones(11), np.zeros(11)], 1)
    runs = runs_of(Segment(SegmentKind.APPROACH, "b1", path, d, False))
    assert [r.direction for r in runs] == [1, -1]
    assert [r.last_of_segment for r in runs] == [False, True]
    seg = _straight_segment(SegmentKind.DELIVER, 0.5, 1.5, True)
    (run,) = runs_of(seg)
    assert run.pushing and run.box_path is not None


def test_drift_is_measured_against_the_nearby_planned_box_path() -> None:
    seg = _straight_segment(SegmentKind.DELIVER, 0.5, 1.5, True)
    assert seg.box_path is not None
    on_path_ahead = seg.box_path[5] + [0.0, 0.0, 0.0]
    assert drift_from_path(on_path_ahead, seg.box_path, 3) == pytest.approx(0.0)
    sideways = seg.box_path[4] + [0.0, 0.05, 0.0]
    assert drift_from_path(sideways, seg.box_path, 4) == pytest.approx(0.05)


def test_retreat_is_refused_into_a_wall_or_a_box() -> None:
    sc = Scenario(boxes=(Placement("b1", 2.0, 2.0),), goals=(Placement("g1", 3.0, 3.0),),
                  assignment=(("b1", "g1"),), robot=(0.2, 1.0, 0.0))
    boxes = sc.box_poses()
    assert retreat_poses(np.array([0.2, 1.0, 0.0]), 0.2, sc, boxes) is None  # wall behind
    ok = retreat_poses(np.array([1.5, 1.0, 0.0]), 0.2, sc, boxes)
    assert ok is not None and ok[-1, 0] == pytest.approx(1.3)
    behind = np.array([[1.25, 1.0, 0.0]])
    assert retreat_poses(np.array([1.5, 1.0, 0.0]), 0.2, sc, behind) is None


def test_expert_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError):
        ExpertConfig(drift_tolerance=-0.1)
    with pytest.raises(ValueError):
        ExpertConfig(max_replans=-1)
    with pytest.raises(ValueError):
        ExpertConfig(planner_margin=math.nan)


def test_predict_reads_dict_observations_only_for_their_batch_shape() -> None:
    env = gym.make("ReloPush-m3-v0", obs_mode="goal")
    obs, _ = env.reset(seed=2)
    expert = ReloPushExpert(env)
    action, _ = expert.predict(obs, episode_start=np.array([True]))
    assert action.shape == (2,)
    batched = {k: np.asarray(v)[None] for k, v in obs.items()}
    action, _ = expert.predict(batched)
    assert action.shape == (1, 2)


def test_fallback_planner_uses_the_first_success_and_adds_up_time() -> None:
    from agents.expert.planning import FallbackPlanner
    from planners.plan import FailureReason, PlanFailure

    class Fails:
        def plan(self, scenario: Scenario, time_budget_s: float = 1.0) -> Any:
            return PlanFailure(FailureReason.NO_PUSH_EDGE, "too strict", 0.25)

    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=0)
    real = ReloPushExpert(env).planner
    scenario = env.unwrapped.scenario
    plan = FallbackPlanner((Fails(), real)).plan(scenario, time_budget_s=5.0)
    assert plan.success and plan.metrics.planning_time_s > 0.25
    failure = FallbackPlanner((Fails(), Fails())).plan(scenario)
    assert not failure.success and failure.planning_time_s == pytest.approx(0.5)


def test_planner_goal_tolerance_comes_from_the_env() -> None:
    env = gym.make("ReloPush-Push1-v0", position_tolerance=0.04, yaw_tolerance=0.1)
    expert = ReloPushExpert(env)
    planners = getattr(expert.planner, "planners", (expert.planner,))
    for planner in planners:
        assert (planner.config.goal_tolerance, planner.config.yaw_tolerance) == (0.04, 0.1)
    assert expert.controllers[0].source.goal_tolerance == env.unwrapped.config.goal_tolerance


@pytest.mark.parametrize("seed", [0, 1])
def test_expert_ends_push1_clear_of_a_box_at_rest(seed: int) -> None:
    env = gym.make("ReloPush-Push1-v0")
    expert = ReloPushExpert(env)
    info = run_until_done(env, expert, seed=seed)
    assert info["is_success"] and not expert.failed
    assert not info["car_box_contacts"].any() and (info["box_speeds"] < 0.01).all()
    assert info["box_position_errors"].max() <= 0.05


def test_a_requested_replan_plans_again_from_the_current_world() -> None:
    """``replan`` (the labeller's hook) backs off, settles and plans anew; the episode goes on."""
    env = gym.make("ReloPush-Push1-v0")
    env.reset(seed=7)
    expert = ReloPushExpert(env)
    controller = expert.controllers[0]
    controller.replan("before any plan")  # nothing to re-plan yet: ignored
    assert controller.stats.n_replans == 0
    for _ in range(30):
        env.step(expert.act())
    first = controller.plan
    controller.replan("requested")
    assert controller.stats.replan_reasons == ["requested"]
    for _ in range(600):
        *_, terminated, truncated, info = env.step(expert.act())
        if terminated or truncated:
            break
    assert controller.plan is not first and info["is_success"]


def test_start_here_plans_from_where_another_driver_left_the_car() -> None:
    """A take-over mid-episode plans from the current pose, goes on from the car's motion."""
    env = gym.make("ReloPush-Push1-v0")
    env.reset(seed=7)
    for _ in range(25):  # someone else drives: forward, turning
        env.step(np.array([0.8, 0.5], dtype=np.float32))
    world = env.unwrapped.world_state  # type: ignore[attr-defined]
    controller = ReloPushExpert(env).controllers[0]
    controller.start_here()
    assert controller.plan is not None and controller.stats.n_replans == 0
    start = controller.plan.segments[0].path[0]
    assert np.hypot(*(start[:2] - world.robot[:2])) < 1e-6
    car, dt = controller.source.car, float(env.unwrapped.config.control_dt)  # type: ignore[attr-defined]
    speed, step = world.speed / car.max_speed, car.max_accel * dt / car.max_speed
    first = controller.act()  # rate-limited from the car's measured speed, not from a stop
    assert speed > 0.05 and abs(first[0] - speed) <= step + 1e-6
    for _ in range(600):
        *_, terminated, truncated, info = env.step(controller.act())
        if terminated or truncated:
            break
    assert info["is_success"] and controller.stats.n_replans == 0


def test_expert_parks_the_car_in_reach_through_the_policy_spec() -> None:
    from agents.evaluation import EvalSpec, episode_record

    spec = EvalSpec(env_id="ReloPush-Reach-v0", n_episodes=3, seed=100, policy="expert")
    records = [episode_record(spec, k) for k in range(3)]
    # Each episode ends parked: within 5 cm and 10 deg of the target and at rest, which is
    # the env's own success test (its is_success), in well under the 300-step limit.
    assert [r["success"] for r in records] == [True, True, True]
    assert all(r["n_steps"] < 200 and r["driven_length_m"] > 0.3 for r in records)
