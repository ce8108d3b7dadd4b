"""NPR and MP baselines: typed results, valid plans, the MP hand-off fix."""

from __future__ import annotations

import pytest

from planners import FailureReason, MPPlanner, NPRPlanner, Plan, make_planner
from planners.benchmark import load_scenarios
from planners.plan import SegmentKind
from planners.validate import validate_plan


@pytest.mark.parametrize("cls", [NPRPlanner, MPPlanner])
def test_baseline_returns_valid_plan_or_typed_failure(cls: type) -> None:
    planner = cls()
    assert planner.config.paper_mode
    scenario = load_scenarios("m3", (4.0, 5.2))[0]
    result = planner.plan(scenario, time_budget_s=30.0)
    if isinstance(result, Plan):
        report = validate_plan(scenario, result, planner.config)
        assert report.ok, report.problems[:5]
        assert result.metrics.n_prerelocations == 0
    else:
        assert isinstance(result.reason, FailureReason)


def test_mp_backs_off_after_each_delivery() -> None:
    scenario = load_scenarios("m2", (4.0, 5.2))[0]
    scenario = scenario.with_state(scenario.robot, scenario.box_poses())
    planner = MPPlanner()
    result = planner.plan(load_scenarios("m3", (4.0, 5.2))[0], time_budget_s=30.0)
    if not isinstance(result, Plan):
        pytest.skip(f"MP found no plan here ({result.reason})")
    segs = result.segments
    for before, after in zip(segs[:-1], segs[1:], strict=True):
        if before.kind is SegmentKind.DELIVER:
            assert after.kind is SegmentKind.APPROACH
            assert after.direction[0] == -1  # reverses out first


def test_make_planner_names() -> None:
    assert make_planner("relopush").name == "relopush"
    assert make_planner("npr").name == "npr"
    with pytest.raises(ValueError, match="unknown planner"):
        make_planner("astar")
