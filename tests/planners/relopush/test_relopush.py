"""ReloPush end to end: paper cases, re-planning from arbitrary states, fuzzing, failures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners import FailureReason, Plan, PlanFailure, PlannerConfig, ReloPushPlanner
from planners.plan import SegmentKind
from planners.relopush.driver import SearchPass
from planners.validate import validate_plan
from relopush_gym.tasks.instances import load_scenarios
from relopush_gym.tasks.scenario import Placement, Scenario, ScenarioError

WS = (4.0, 5.2)
# the search without the last-resort passes
_OLD = {"push_search": False, "deep_backtracks": 1, "relocation_search": False}


@pytest.fixture(scope="module")
def planner() -> ReloPushPlanner:
    return ReloPushPlanner(PlannerConfig())


def _valid_plan(planner: ReloPushPlanner, scenario: Scenario) -> Plan:
    result = planner.plan(scenario, time_budget_s=20.0)
    assert isinstance(result, Plan), result
    report = validate_plan(scenario, result)
    assert report.ok, report.problems[:5]
    return result


def test_data_2o1r_needs_and_gets_a_blocker_removal(planner: ReloPushPlanner) -> None:
    plan = _valid_plan(planner, load_scenarios("m2", WS)[0])
    assert plan.metrics.n_blocker_removals >= 1
    assert any(s.kind is SegmentKind.CLEAR_BLOCKER for s in plan.segments)


def test_m3_needs_and_gets_a_prerelocation(planner: ReloPushPlanner) -> None:
    scenario = load_scenarios("m3", WS)[0]
    plan = _valid_plan(planner, scenario)
    assert plan.metrics.n_prerelocations >= 1
    # the searched pushes (forward Hybrid A*) and the relocated pushes (box-pose search) are
    # other ways round the prerelocation; the graph mechanisms alone need it
    without = ReloPushPlanner(PlannerConfig(prerelocation=False, blocker_removal=False,
                                            push_search=False, relocation_search=False))
    assert not without.plan(scenario, time_budget_s=20.0).success


@pytest.mark.parametrize("name", ["m3", "m4", "m5", "m6", "m8"])
def test_paper_sample_plans_validate(planner: ReloPushPlanner, name: str) -> None:
    for index in (1, 57):
        plan = _valid_plan(planner, load_scenarios(name, WS)[index])
        assert plan.metrics.total_length_m > plan.metrics.push_length_m > 0.0
        assert len(plan.delivery_order) == len(load_scenarios(name, WS)[index].boxes)


def test_wider_workspace_also_validates(planner: ReloPushPlanner) -> None:
    _valid_plan(planner, load_scenarios("m5", (4.0, 5.4))[3])


def test_replans_from_a_mid_plan_state(planner: ReloPushPlanner) -> None:
    scenario = load_scenarios("m3", WS)[2]
    plan = _valid_plan(planner, scenario)
    first = plan.delivery_order[0]
    names = [b.name for b in scenario.boxes]
    boxes = scenario.box_poses()
    cut = max(i for i, s in enumerate(plan.segments) if s.box == first and s.pushing)
    for seg in plan.segments[: cut + 1]:
        if seg.pushing and seg.box_path is not None:
            boxes[names.index(seg.box)] = seg.box_path[-1]
    mid = scenario.with_state(plan.segments[cut].path[-1], boxes)
    again = _valid_plan(planner, mid)
    assert first not in again.delivery_order
    assert all(s.box != first for s in again.segments if s.pushing)


def test_box_already_at_goal_is_not_pushed(planner: ReloPushPlanner) -> None:
    scenario = load_scenarios("m3", WS)[4]
    goals = scenario.goal_poses()
    moved = scenario.box_poses()
    moved[1] = goals[1] + [0.03, -0.02, np.deg2rad(5.0)]  # within the env's tolerance
    try:
        mid = scenario.with_state(np.array(scenario.robot), moved)
    except ScenarioError:
        pytest.skip("perturbed goal overlaps another box")
    plan = _valid_plan(planner, mid)
    name = scenario.boxes[1].name
    assert name not in plan.delivery_order
    assert all(s.box != name for s in plan.segments if s.pushing)


def test_rotated_box_is_pushed_on_its_faces(planner: ReloPushPlanner) -> None:
    scenario = load_scenarios("m3", WS)[5]
    boxes = scenario.box_poses()
    boxes[0, 2] = np.deg2rad(20.0)
    plan = _valid_plan(planner, scenario.with_state(np.array(scenario.robot), boxes))
    name = scenario.boxes[0].name
    first = next(s for s in plan.segments if s.pushing and s.box == name)
    assert first.box_path is not None
    face = (first.box_path[0, 2] - boxes[0, 2]) % (np.pi / 2)
    assert min(face, np.pi / 2 - face) < 1e-6


def test_goal_crossing_a_wall_is_an_invalid_scenario(planner: ReloPushPlanner) -> None:
    base = load_scenarios("m3", WS)[0]
    goals = (replace(base.goals[0], x=0.02),) + base.goals[1:]
    result = planner.plan(replace(base, goals=goals))
    assert isinstance(result, PlanFailure)
    assert result.reason is FailureReason.INVALID_SCENARIO


def test_tiny_budget_is_reported_not_hung(planner: ReloPushPlanner) -> None:
    result = planner.plan(load_scenarios("m8", WS)[0], time_budget_s=1e-3)
    assert isinstance(result, PlanFailure)
    assert result.reason is FailureReason.TIME_BUDGET_EXCEEDED
    assert result.planning_time_s < 1.0


def _random_scenario(rng: np.random.Generator, n: int) -> Scenario | None:
    pts: list[np.ndarray] = []
    while len(pts) < 2 * n + 1:
        p = rng.uniform([0.4, 0.4], [3.6, 4.8])
        if all(np.hypot(*(p - q)) > 0.75 for q in pts):
            pts.append(p)
    boxes = tuple(Placement(f"b{i}", *pts[i]) for i in range(n))
    goals = tuple(Placement(f"d{i}", *pts[n + i]) for i in range(n))
    robot = (float(pts[-1][0]), float(pts[-1][1]), float(rng.uniform(-np.pi, np.pi)))
    try:
        return Scenario(boxes, goals, tuple((f"b{i}", f"d{i}") for i in range(n)), robot)
    except ScenarioError:
        return None


def test_fuzzed_scenarios_plan_or_fail_typed_within_budget(planner: ReloPushPlanner,
                                                           rng: np.random.Generator) -> None:
    done = 0
    while done < 6:
        scenario = _random_scenario(rng, int(rng.integers(1, 4)))
        if scenario is None:
            continue
        done += 1
        result = planner.plan(scenario, time_budget_s=3.0)
        if isinstance(result, Plan):
            report = validate_plan(scenario, result)
            assert report.ok, report.problems[:5]
        else:
            assert isinstance(result.reason, FailureReason)
            assert result.planning_time_s < 3.0 + 1.5


def test_inflated_obstacles_and_wall_margin_still_plan() -> None:
    # the expert asks for a margin around boxes and walls; push-in and retreat stay possible
    planner = ReloPushPlanner(PlannerConfig(obstacle_margin=0.03, wall_margin=0.02))
    scenario = load_scenarios("m4", WS)[0]
    plan = _valid_plan(planner, scenario)
    assert plan.metrics.n_prerelocations >= 1


def test_replan_starting_in_contact_backs_out_first(planner: ReloPushPlanner) -> None:
    scenario = load_scenarios("m3", WS)[3]
    plan = _valid_plan(planner, scenario)
    push = next(i for i, s in enumerate(plan.segments) if s.pushing)
    boxes = scenario.box_poses()
    names = [b.name for b in scenario.boxes]
    seg = plan.segments[push]
    assert seg.box_path is not None
    boxes[names.index(str(seg.box))] = seg.box_path[-1]
    mid = scenario.with_state(seg.path[-1], boxes)  # the car touches the box it pushed
    again = _valid_plan(ReloPushPlanner(PlannerConfig(obstacle_margin=0.03)), mid)
    assert again.segments[0].direction[0] == -1


# a random layout (relopush_gym.tasks.layouts, seed [9, 3], #14) whose boxes each reach their goals
# alone, but every delivery order dead-ends until one box is pushed out of the way
_PARK_LINE = ("mo:b1,2.0360651534756515,4.552141884798222,0.0,4;b2,3.0469168851573767,"
              "1.1415527536951837,0.0,4;b3,3.2012619980940915,2.009758350307891,0.0,4!robot:"
              "1.472705723621822,2.330759501477203,1.0072229092372043!goal:d1,"
              "1.8362666428399494,2.753573616020777,0.0,4;d2,1.6449954783828455,"
              "3.9963692759915537,0.0,4;d3,0.7078002578357717,4.7733265663849265,0.0,4!"
              "assign:b1,d1;b2,d2;b3,d3")


def test_parking_a_box_solves_a_dead_end() -> None:
    from relopush_gym.tasks.instances import parse_line

    scenario = parse_line(_PARK_LINE)
    stuck = ReloPushPlanner(PlannerConfig(max_parks=0, **_OLD)).plan(scenario)
    assert not stuck.success
    # the parking pass alone (with relocated pushes the pass in its place may relocate instead)
    result = ReloPushPlanner(PlannerConfig(relocation_search=False)).plan(scenario)
    assert result.success
    assert validate_plan(scenario, result).ok
    assert result.metrics.n_blocker_removals >= 1
    assert _valid_plan(ReloPushPlanner(PlannerConfig()), scenario).delivery_order


# random layouts (relopush_gym.tasks.layouts via scripts.experiments.planner_sweep random
# --seed 9) that every box solves alone but the search without the last-resort passes could
# not plan
_PUSH_LINE = ("mo:b1,3.3627183196448285,4.421829994724394,0.0,4;b2,2.9396273919639286,"
              "0.6878541306883286,0.0,4;b3,1.5779588983803867,0.42118254341205014,0.0,4!robot:"
              "1.1866083699754482,0.8651038460602907,-1.7313224158583398!goal:d1,"
              "2.4831267221406614,1.8441024139375677,0.0,4;d2,3.019795745660907,"
              "1.7233803899728501,0.0,4;d3,3.569374183794817,0.9802348799711194,0.0,4!"
              "assign:b1,d1;b2,d2;b3,d3")
_DEEP_LINE = ("mo:b1,2.1510187883824865,2.7562908232076104,0.0,4;b2,0.8974786724446121,"
              "0.6339980973170278,0.0,4;b3,2.3168980651117597,2.0097811996127835,0.0,4;b4,"
              "2.506811464513499,3.786643952584488,0.0,4;b5,1.1678721520090831,"
              "2.8908822378180505,0.0,4!robot:3.3976039557717517,0.9543714862568716,"
              "0.22552343059236835!goal:d1,1.609244374127115,0.9968470677618289,0.0,4;d2,"
              "1.2227972569241619,2.3784434734091646,0.0,4;d3,3.4846319321165034,"
              "2.399311635416046,0.0,4;d4,2.6105499551782265,2.1048273519397735,0.0,4;d5,"
              "1.9883816545874646,3.4312654987934015,0.0,4!assign:b1,d1;b2,d2;b3,d3;b4,d4;b5,d5")


def _line(text: str) -> Scenario:
    from relopush_gym.tasks.instances import parse_line
    from relopush_gym.tasks.scenario import fit_goals

    return fit_goals(parse_line(text))


def test_searched_push_delivers_the_box_the_graph_cannot() -> None:
    scenario = _line(_PUSH_LINE)  # random_3 #3: b2 sits 0.69 m from the bottom wall
    assert not ReloPushPlanner(PlannerConfig(**_OLD)).plan(scenario, 30.0).success
    # deep backtracking and parking without the searched pushes fail too (the relocated
    # pushes are switched off: they deliver b2 as well, with a face change)
    alone = {"push_search": False, "relocation_search": False}
    assert not ReloPushPlanner(PlannerConfig(**alone)).plan(scenario, 30.0).success
    result = _valid_plan(ReloPushPlanner(PlannerConfig(relocation_search=False)), scenario)
    assert len(result.delivery_order) == 3
    assert len(_valid_plan(ReloPushPlanner(PlannerConfig()), scenario).delivery_order) == 3


def test_deep_backtracking_finds_another_delivery_order() -> None:
    scenario = _line(_DEEP_LINE)  # random_5 #19
    assert not ReloPushPlanner(PlannerConfig(**_OLD)).plan(scenario, 30.0).success
    config = PlannerConfig(push_search=False, max_parks=0)  # the deep pass alone
    result = _valid_plan(ReloPushPlanner(config), scenario)
    assert len(result.delivery_order) == 5


def test_later_passes_run_only_after_a_dead_end() -> None:
    planner = ReloPushPlanner(PlannerConfig())
    assert planner.passes() == [SearchPass(), SearchPass(park=True, relocate=True),
                                SearchPass(backtracks=20),
                                SearchPass(park=True, push=True),
                                SearchPass(park=True, merged=True),
                                SearchPass(park=True, push=True, relocate=True)]
    assert ReloPushPlanner(PlannerConfig(paper_mode=True)).passes() == [SearchPass()]
    # a paper instance is planned in the first pass, so the later passes change nothing
    scenario = load_scenarios("m4", WS)[3]
    new = _valid_plan(planner, scenario)
    old = _valid_plan(ReloPushPlanner(PlannerConfig(**_OLD)), scenario)
    assert new.delivery_order == old.delivery_order
    assert len(new.segments) == len(old.segments)
    assert all(np.array_equal(a.path, b.path) for a, b in zip(new.segments, old.segments,
                                                            strict=True))
