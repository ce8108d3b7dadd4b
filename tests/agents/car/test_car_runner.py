"""The hardware runner: the same episode as the evaluator on SimCar, holds on a real-time car."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.car import CarFaultError, Fault, SimCar
from agents.car.runner import HOLD, Observer, car_policy, run_on_car
from agents.evaluation import REQUIRED_FIELDS, run_episode
from agents.expert import ReloPushExpert, execution_planner, expert_config
from agents.policies import PolicySpecError
from relopush_gym.envs.state_source import EnvStateSource, GoalTolerance
from relopush_gym.sim.state import DriveCommand, WorldState
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.instances import load_instances, paper_instance_path


@pytest.fixture(scope="module")
def scenario() -> Any:
    return load_instances(paper_instance_path("m3"))[1]


def test_dry_run_is_the_evaluators_episode(scenario: Any) -> None:
    cfg = expert_config()
    env = gym.make("ReloPush-m3-v0")
    ref = run_episode(env, ReloPushExpert(env, execution_planner("relopush", cfg), cfg), seed=0,
                      options={"scenario": scenario}).metrics
    env2 = gym.make("ReloPush-m3-v0")
    env2.reset(seed=0, options={"scenario": scenario})
    source = EnvStateSource(env2)
    policy = car_policy("expert", source, cfg, execution_planner("relopush", cfg))
    base: Any = env2.unwrapped
    got = run_on_car(SimCar(env2), source, policy, Observer(base.config, scenario.goal_poses()),
                     900.0)
    assert got.fault is None and got.holds == 0
    assert got.metrics.success is ref.success is True
    assert got.metrics.n_steps == ref.n_steps
    np.testing.assert_allclose(got.metrics.final_position_errors_m, ref.final_position_errors_m,
                               atol=1e-6)  # the deadband and clamps change nothing here
    assert list(got.to_json())[:len(REQUIRED_FIELDS)] == list(REQUIRED_FIELDS)
    assert list(got.to_json())[-2:] == ["fault", "hold_ticks"]


@pytest.mark.parametrize("obs_mode", ["state", "goal", "ego", "ego_goal"])
def test_observer_builds_the_envs_observation(scenario: Any, obs_mode: str) -> None:
    """Fed the world at every step, the observer gives the env's observation and success."""
    env = gym.make("ReloPush-m3-v0", obs_mode=obs_mode)
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    base: Any = env.unwrapped
    observer = Observer(base.config, base.scenario.goal_poses())
    observer.status(base.world_state)
    touched = moved = 0
    for _ in range(40):  # a full-left turn into box b2: the contact and rest flags change
        obs, _, _, _, info = env.step(np.array([0.5, 1.0], np.float32))
        status = observer.status(base.world_state)
        got = observer(base.world_state, status)
        np.testing.assert_array_equal(status.settled, info["boxes_settled"])
        touched += bool(info["car_box_contacts"].any())
        moved += not info["boxes_settled"].all()
        for key in obs if isinstance(obs, dict) else [None]:
            np.testing.assert_array_equal(got if key is None else got[key],
                                          obs if key is None else obs[key])
    assert touched > 0 and moved > 0


class _FakeCar:
    """A real-time car that records every command and whose world never changes."""

    def __init__(self, scenario: Any) -> None:
        self.sends: list[tuple[float, DriveCommand]] = []
        self.stopped = 0
        self._world = WorldState(0.0, np.array(scenario.robot), 0.0, 0.0, scenario.box_poses())
        self._fault: tuple[Fault, str] | None = None

    car = property(lambda self: CarSpec())
    realtime = property(lambda self: True)
    fault = property(lambda self: self._fault)

    def read_state(self) -> WorldState:
        return self._world

    def send(self, command: DriveCommand) -> DriveCommand:
        if self._fault is not None:
            raise CarFaultError(*self._fault)
        self.sends.append((time.monotonic(), command))
        return command

    def trip(self, fault: Fault, detail: str = "") -> None:
        self._fault = (fault, detail)

    def rearm(self) -> None:
        self._fault = None

    def stop(self) -> None:
        self.stopped += 1

    def close(self) -> None:
        self.stop()


class _Source:
    def __init__(self, car: _FakeCar, scenario: Any) -> None:
        self.car_, self.scenario = car, scenario

    world_state = property(lambda self: self.car_.read_state())
    car = property(lambda self: CarSpec())
    control_dt = property(lambda self: 0.05)
    goal_tolerance = property(lambda self: GoalTolerance(0.1, 0.26))


class _SlowPolicy:
    """Thinks 0.3 s on its first call (a plan), then drives; done after ``n`` actions."""

    def __init__(self, n: int, action: Any = (0.5, 0.0)) -> None:
        self.calls, self.n, self.action = 0, n, np.array(action, dtype=np.float32)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        self.calls += 1
        if self.calls == 1:
            time.sleep(0.3)
        return self.action, state

    @property
    def finished(self) -> bool:
        return self.calls > self.n


def _run_limited(scenario: Any, policy: Any, max_time_s: float) -> tuple[_FakeCar, Any]:
    car = _FakeCar(scenario)
    env: Any = gym.make("ReloPush-m3-v0").unwrapped
    result = run_on_car(car, _Source(car, scenario), policy,
                        Observer(env.config, scenario.goal_poses()), max_time_s)
    return car, result


def _run(scenario: Any, policy: Any) -> tuple[_FakeCar, Any]:
    return _run_limited(scenario, policy, 10.0)


def test_holds_while_the_policy_thinks_and_stops_at_the_end(scenario: Any) -> None:
    car, result = _run(scenario, _SlowPolicy(3))
    commands = [c for _, c in car.sends]
    # the first think (0.3 s) spans 6 periods of 0.05 s; under load a later, fast predict can
    # also miss its tick and get a hold, so holds are counted, not assumed to come first only
    assert commands[:4] == [HOLD] * 4 and result.holds == commands.count(HOLD)
    assert [c.speed for c in commands if c != HOLD] == pytest.approx([0.5, 0.5, 0.5])
    gaps = np.diff([t for t, _ in car.sends])
    assert gaps.max() < 0.05 + 0.03  # the stream never pauses beyond a period (+ jitter)
    assert car.stopped == 1 and result.fault is None


def test_nan_action_ends_the_episode_with_a_latched_fault(scenario: Any) -> None:
    car, result = _run(scenario, _SlowPolicy(3, action=(np.nan, 0.0)))
    assert car.fault[0] is Fault.NAN_COMMAND and "non-finite" in result.fault
    assert car.stopped == 1 and not result.metrics.success


def test_policy_exception_still_stops_the_car(scenario: Any) -> None:
    class Broken(_SlowPolicy):
        def predict(self, *a: Any, **k: Any) -> tuple[np.ndarray, Any]:
            raise RuntimeError("boom")

    car = _FakeCar(scenario)
    env: Any = gym.make("ReloPush-m3-v0").unwrapped
    with pytest.raises(RuntimeError, match="boom"):
        run_on_car(car, _Source(car, scenario), Broken(1),
                   Observer(env.config, scenario.goal_poses()), 10.0)
    assert car.stopped == 1 and car.fault == (Fault.EXCEPTION, "RuntimeError: boom")


def test_learned_policy_specs_act_on_the_observers_observation(scenario: Any) -> None:
    """A spec the eval harness takes drives the car too; a missing model is a typed error."""
    car = _FakeCar(scenario)
    env = gym.make("ReloPush-m3-v0")
    with pytest.raises(PolicySpecError, match="not found"):
        car_policy("sac:model.zip", _Source(car, scenario), env=env)
    with pytest.raises(ValueError, match="needs the env"):
        car_policy("random", _Source(car, scenario))
    got = run_on_car(car, _Source(car, scenario), car_policy("random", _Source(car, scenario),
                     env=env), Observer(env.unwrapped.config, scenario.goal_poses()), 0.5)
    assert got.fault is None and len(car.sends) >= 5 and car.stopped == 1


def test_a_frozen_state_source_ends_the_episode_on_the_wall_clock(scenario: Any) -> None:
    """Motion capture that stops updating must not keep a real car driving past the limit."""
    start = time.monotonic()
    car, result = _run_limited(scenario, _SlowPolicy(10**9), max_time_s=1.0)
    assert 1.0 <= time.monotonic() - start < 30.0
    assert car.stopped == 1 and result.fault is None and len(car.sends) >= 10
