"""Episode runner, metrics, summary and parallel evaluation."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401  (registers the envs)
from agents import ReloPushExpert
from agents.evaluation import (
    REQUIRED_FIELDS,
    EpisodeMetrics,
    EvalSpec,
    evaluate,
    run_episode,
)
from agents.summary import summarize_episodes
from relopush_gym.tasks.instances import paper_instance_path


def test_run_episode_measures_a_successful_m3_episode() -> None:
    env = gym.make("ReloPush-m3-v0")
    trace = run_episode(env, ReloPushExpert(env), seed=0)
    m = trace.metrics
    assert m.success and m.planner_solved
    dt = env.unwrapped.config.control_dt
    assert m.execution_time_s == pytest.approx(m.n_steps * dt)
    steps = np.hypot(*np.diff(trace.robot_path[:, :2], axis=0).T)
    assert m.driven_length_m == pytest.approx(steps.sum())
    assert m.driven_length_m > 5.0
    assert trace.robot_path.shape == (m.n_steps + 1, 3)
    assert trace.box_paths.shape == (m.n_steps + 1, 3, 3)
    assert len(m.final_position_errors_m) == 3
    assert max(m.final_position_errors_m) <= 0.10
    assert 0.0 < m.max_box_error_m < 0.08
    d = m.to_json()
    assert tuple(d)[: len(REQUIRED_FIELDS)] == REQUIRED_FIELDS
    json.dumps(d)


def _metrics(success: bool, solved: bool, t: float, losses: int) -> EpisodeMetrics:
    return EpisodeMetrics(success, t, losses, losses, 10.0, 0.01, 0.5, solved, int(t * 10), 0,
                          (0.01,), (0.02,), 1.0)


def test_summary_counts_and_means() -> None:
    ms = [_metrics(True, True, 100.0, 0), _metrics(True, True, 120.0, 1),
          _metrics(False, True, 400.0, 2), _metrics(False, False, 0.0, 0)]
    s = summarize_episodes(ms)
    assert (s.n_episodes, s.n_planner_solved, s.n_success) == (4, 3, 2)
    assert s.execution_success == pytest.approx(2 / 3)
    assert s.execution_time_s == pytest.approx((110.0, 10.0))  # successful episodes only
    assert s.contact_losses[0] == pytest.approx(1.0)  # over planner-solved episodes
    assert s.sim_time_s == pytest.approx(620.0)
    empty = summarize_episodes([_metrics(False, False, 0.0, 0)])
    assert math.isnan(empty.execution_success) and math.isnan(empty.execution_time_s[0])


def test_parallel_evaluation_matches_serial_on_paper_instances() -> None:
    spec = EvalSpec("ReloPush-m3-v0", 2, instances=str(paper_instance_path("m3")))
    serial = list(evaluate(spec, workers=1))
    parallel = list(evaluate(spec, workers=2))
    assert [m.episode for m in parallel] == [0, 1]
    for a, b in zip(serial, parallel, strict=True):
        assert a.success and a.planner_solved
        assert (a.execution_time_s, a.n_replans, a.driven_length_m) == (
            b.execution_time_s, b.n_replans, b.driven_length_m)


def test_bad_evaluation_requests_are_rejected() -> None:
    with pytest.raises(ValueError):
        EvalSpec("ReloPush-m3-v0", 0)
    spec = EvalSpec("ReloPush-m3-v0", 1000, instances=str(paper_instance_path("m3")))
    with pytest.raises(ValueError, match="line 999"):
        next(evaluate(spec))
    with pytest.raises(ValueError):
        next(evaluate(EvalSpec("ReloPush-m3-v0", 1), workers=0))


def test_knocked_box_closed_loop_recovers_open_loop_does_not() -> None:
    from agents import ExpertConfig
    from agents.evaluation import Disturbance

    env = gym.make("ReloPush-m3-v0")
    closed = run_episode(env, ReloPushExpert(env), seed=0, disturbance=Disturbance()).metrics
    assert closed.disturbed and closed.success
    assert closed.n_contact_losses == 1 and closed.replan_reasons[0] == "contact"
    open_loop = ReloPushExpert(env, config=ExpertConfig(closed_loop=False))
    m = run_episode(env, open_loop, seed=0, disturbance=Disturbance()).metrics
    assert m.disturbed and not m.success
    assert m.n_contact_losses == 1 and m.n_replans == 0
    assert m.n_steps < env.spec.max_episode_steps  # ends when the plan is used up
    undisturbed = run_episode(env, open_loop, seed=0).metrics
    assert undisturbed.success and undisturbed.n_contact_losses == 0
