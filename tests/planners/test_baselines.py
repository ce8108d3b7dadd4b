"""NPR and MP baselines: typed results, valid plans, the MP hand-off fix."""

from __future__ import annotations

import numpy as np
import pytest

from planners import FailureReason, MPPlanner, NPRPlanner, Plan, make_planner
from planners.plan import SegmentKind
from planners.validate import validate_plan
from relopush_gym.tasks.instances import load_scenarios
from relopush_gym.tasks.scenario import Placement, Scenario


@pytest.mark.parametrize("cls", [NPRPlanner, MPPlanner])
def test_baseline_returns_valid_plan_or_typed_failure(cls: type) -> None:
    planner = cls()
    assert planner.config.paper_mode
    scenario = load_scenarios("m3", (4.0, 5.2))[0]
    result = planner.plan(scenario, time_budget_s=30.0)
    if isinstance(result, Plan):
        report = validate_plan(scenario, result)
        assert report.ok, report.problems[:5]
        assert result.metrics.n_prerelocations == 0
    else:
        assert isinstance(result.reason, FailureReason)


def test_mp_backs_off_after_each_delivery() -> None:
    # two boxes in open space, each pushed straight up to its goal
    scenario = Scenario((Placement("b1", 1.0, 1.5), Placement("b2", 3.0, 1.5)),
                        (Placement("d1", 1.0, 3.0), Placement("d2", 3.0, 3.0)),
                        (("b1", "d1"), ("b2", "d2")), (2.0, 0.8, np.pi / 2))
    planner = MPPlanner()
    result = planner.plan(scenario, time_budget_s=30.0)
    assert isinstance(result, Plan), result
    assert validate_plan(scenario, result).ok
    segs = result.segments
    after_delivery = [b for a, b in zip(segs[:-1], segs[1:], strict=True)
                      if a.kind is SegmentKind.DELIVER]
    assert after_delivery
    for seg in after_delivery:
        assert seg.kind is SegmentKind.APPROACH
        assert seg.direction[0] == -1  # reverses out of the delivered box first


def test_make_planner_names() -> None:
    assert make_planner("relopush").name == "relopush"
    assert make_planner("npr").name == "npr"
    with pytest.raises(ValueError, match="unknown planner"):
        make_planner("astar")
