"""The repair chain's order and budgets, and the slide anticipation's estimate and trim."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from agents.expert.execution import Run
from agents.expert.repair import RepairPlanner
from agents.expert.slide import PendingSlide, SlideEstimate, floor_model_slide, trim_run
from planners.plan import FailureReason, Plan, PlanFailure, Segment, SegmentKind, compute_metrics
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.tasks.scenario import Placement, Scenario

TOL = GoalTolerance(0.05, math.radians(10.0))


def _scenario() -> Scenario:
    return Scenario((Placement("b1", 2.0, 2.0),), (Placement("d1", 2.0, 2.06),),
                    (("b1", "d1"),), (2.0, 1.2, math.pi / 2))


def _plan(sc: Scenario, end_y: float, t: float) -> Plan:
    path = np.array([[2.0, 1.2, math.pi / 2], [2.0, 1.3, math.pi / 2]])
    seg = Segment(SegmentKind.APPROACH, "b1", path, np.ones(2, np.int8), False)
    return Plan((seg,), compute_metrics((seg,), t), np.array([[2.0, end_y, 0.0]]), ("b1",))


@dataclass
class Fake:
    """A planner that records its calls and answers a fixed result."""

    name: str
    result: object
    calls: list[tuple[str, float]] = field(default_factory=list)

    def plan(self, scenario: Scenario, time_budget_s: float = 1.0) -> Plan | PlanFailure:
        self.calls.append((self.name, time_budget_s))
        return self.result  # type: ignore[return-value]


def _chain(full: object, fix: object) -> tuple[RepairPlanner, Fake, Fake]:
    a, b = Fake("full", full), Fake("fix", fix)
    return RepairPlanner(a, b, 10.0, 3.0, TOL), a, b


def test_first_plans_and_other_reasons_try_the_full_planner_first() -> None:
    sc = _scenario()
    ok = _plan(sc, 2.06, 0.1)
    chain, full, fix = _chain(ok, ok)
    assert chain.plan(sc, None) is ok and chain.plan(sc, "bystander") is ok
    assert full.calls == [("full", 10.0), ("full", 10.0)] and fix.calls == []


def test_a_goal_replan_corrects_first_and_a_failed_full_replan_falls_back() -> None:
    sc = _scenario()
    fixed = _plan(sc, 2.06, 0.2)
    fail = PlanFailure(FailureReason.NO_PUSH_EDGE, "none", 0.5)
    chain, full, fix = _chain(fail, fixed)
    out = chain.plan(sc, "goal")
    assert isinstance(out, Plan) and full.calls == [] and fix.calls == [("fix", 3.0)]
    out = chain.plan(sc, "contact")  # the full planner fails: corrections, times added
    assert isinstance(out, Plan) and out.metrics.planning_time_s == pytest.approx(0.7)
    chain, full, fix = _chain(fixed, fail)
    out = chain.plan(sc, "goal")  # no correction applies: the full planner
    assert out is not fixed and isinstance(out, Plan)
    assert [c[0] for c in fix.calls + full.calls] == ["fix", "full"]
    assert out.metrics.planning_time_s == pytest.approx(0.7)


def test_no_corrector_is_the_plain_planner() -> None:
    sc = _scenario()
    fail = PlanFailure(FailureReason.NO_PUSH_EDGE, "none", 0.5)
    full = Fake("full", fail)
    assert RepairPlanner(full, None, 10.0, 3.0, TOL).plan(sc, "goal") is fail


def test_slide_estimate_starts_at_the_floor_model_and_learns() -> None:
    prior = floor_model_slide(0.263, 0.4)
    assert prior == pytest.approx(0.263 ** 2 / (2 * 0.4 * 9.81))
    est = SlideEstimate(prior)
    assert est.value == pytest.approx(prior)
    for _ in range(3):
        est.observe(0.02)
    assert est.value == pytest.approx((prior + 0.06) / 4)
    est.observe(1.0)  # an outlier is clipped, and so is the estimate
    assert est.value <= est.limit


def test_pending_slide_adds_the_cut_to_the_overshoot_along_the_heading() -> None:
    p = PendingSlide(0, np.array([1.0, 1.0, math.pi / 2]), math.pi / 2, 0.0, trimmed=0.01)
    assert p.slide(np.array([1.003, 1.015, 0.0])) == pytest.approx(0.025)
    assert p.slide(np.array([1.0, 0.995, 0.0])) == pytest.approx(0.005)


def test_trim_run_shortens_the_path_and_box_path_by_the_distance() -> None:
    s = np.linspace(0.0, 0.5, 11)
    poses = np.column_stack([s, np.zeros_like(s), np.zeros_like(s)])
    box = poses + [0.375, 0.0, 0.0]
    seg = Segment(SegmentKind.DELIVER, "b1", poses, np.ones(11, np.int8), True, box)
    run = Run(poses, 1, seg, box, True)
    cut = trim_run(run, 0.018)
    assert cut.poses[-1, 0] == pytest.approx(0.482)
    assert cut.box_path is not None and cut.box_path[-1, 0] == pytest.approx(0.857)
    assert len(cut.poses) == len(cut.box_path)
    assert trim_run(run, 0.0) is run
    assert trim_run(run, 2.0).poses[-1, 0] == pytest.approx(0.002)  # never below keep
