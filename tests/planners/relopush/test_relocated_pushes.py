"""Relocated pushes: face changes found by the box-pose search, then delivery."""

from __future__ import annotations

import numpy as np

from planners import Plan, PlannerConfig, ReloPushPlanner
from planners.plan import SegmentKind
from planners.relopush.driver import SearchPass
from planners.validate import validate_plan
from relopush_gym.tasks.scenario import Placement, Scenario, fit_goals

# seed-9 random_7 #5, box b3 alone: it sits 0.57 m below the top wall, too close for the car
# to stand above it, and its goal lies 0.81 m lower and 0.49 m to the left. No push on one face
# gets there at r_push = 1.55 m; pushing it left first, then down from above, does.
_ALONE = Scenario((Placement("b3", 2.431986, 4.626216),), (Placement("d3", 1.945574, 3.819515),),
                  (("b3", "d3"),), (1.452000, 3.094581, 0.072667))


def test_a_box_that_needs_a_face_change_is_delivered_and_the_plan_validates() -> None:
    scenario = fit_goals(_ALONE)
    plan = ReloPushPlanner(PlannerConfig()).plan(scenario, 30.0)
    assert isinstance(plan, Plan)
    kinds = [s.kind for s in plan.segments if s.pushing]
    assert kinds[-1] is SegmentKind.DELIVER and kinds.count(SegmentKind.PRERELOCATE) >= 1
    report = validate_plan(scenario, plan)
    assert report.ok, report.problems
    goal = scenario.goal_poses()[0]
    assert np.hypot(*(report.final_box_poses[0, :2] - goal[:2])) <= 0.05


def test_without_relocation_search_the_same_box_fails() -> None:
    plan = ReloPushPlanner(PlannerConfig(relocation_search=False)).plan(fit_goals(_ALONE), 30.0)
    assert not isinstance(plan, Plan)


def test_relocated_pushes_come_in_two_passes_only_when_switched_on() -> None:
    """One cheap pass in place of the parking pass, one last pass with the searched pushes."""
    on = ReloPushPlanner(PlannerConfig()).passes()
    off = ReloPushPlanner(PlannerConfig(relocation_search=False)).passes()
    assert [p.relocate for p in on] == [False, True] + [False] * (len(on) - 3) + [True]
    assert on[1] == SearchPass(park=True, relocate=True) and off[1] == SearchPass(park=True)
    assert on[-1].push and [p for p in on if not p.relocate] == [off[0]] + off[2:]


def _line(text: str) -> Scenario:
    from relopush_gym.tasks.instances import parse_line

    return fit_goals(parse_line(text))


# seed-9 random_9 #28 (scripts.experiments.planner_sweep random --seed 9): a relocation whose
# face change the car cannot drive to (Hybrid A* finds no path) has to be searched again without it
_RETRY = (
        "mo:b1,0.6900328309805066,1.297452027245086,0.0,4;b2,3.2695143185284867,4.04086640047"
        "4547,0.0,4;b3,1.5358393422350471,4.832941401753393,0.0,4;b4,1.5772870604793119,2.080"
        "827660821176,0.0,4;b5,3.242988659625325,2.3510285888942817,0.0,4;b6,2.11063972791534"
        ",4.638538170208297,0.0,4;b7,2.068522623303603,2.69938740900575,0.0,4;b8,0.6152381792"
        "40419,1.902569512945988,0.0,4;b9,2.33662842683628,1.014194520143879,0.0,4!robot:1.41"
        "63967346695192,1.5784737592141342,-0.6215244761829593!goal:d1,0.7726431879412415,2.1"
        "84844196255855,0.0,4;d2,2.5640135345192308,2.2272064055657466,0.0,4;d3,0.61281834869"
        "2721,4.471441485048988,0.0,4;d4,0.42626763216013974,1.682371438926094,0.0,4;d5,1.694"
        "9787222709762,0.8010914878090851,0.0,4;d6,3.572168605897192,0.40064731701806994,0.0,"
        "4;d7,2.6878819721202944,1.4911390405182994,0.0,4;d8,1.1259344808729534,1.14060364773"
        "45416,0.0,4;d9,0.5530523035103958,1.1953208538950926,0.0,4!assign:b1,d1;b2,d2;b3,d3;"
        "b4,d4;b5,d5;b6,d6;b7,d7;b8,d8;b9,d9")
# seed-21 random_3 #28: the search's pushes put b1 on its goal themselves
_DIRECT = (
        "mo:b1,3.4943668918717785,0.9923964330241113,0.0,4;b2,3.5819073244293445,4.0877927733"
        "42531,0.0,4;b3,3.3898902742371138,2.939811367573375,0.0,4!robot:0.892489525708407,1."
        "9457647568582157,1.239257645470376!goal:d1,2.38653289257402,2.192239897665599,0.0,4;"
        "d2,0.7495143308191612,1.7620271636987224,0.0,4;d3,0.3636241959141715,4.2369447328437"
        "58,0.0,4!assign:b1,d1;b2,d2;b3,d3")


def test_a_relocation_the_car_cannot_drive_is_searched_again_without_that_face() -> None:
    scenario = _line(_RETRY)
    assert not ReloPushPlanner(PlannerConfig(relocation_retries=0)).plan(scenario, 60.0).success
    plan = ReloPushPlanner(PlannerConfig()).plan(scenario, 60.0)
    assert isinstance(plan, Plan)
    report = validate_plan(scenario, plan)
    assert report.ok, report.problems[:3]


def test_pushes_that_put_the_box_on_its_goal_deliver_it(monkeypatch) -> None:
    from planners.relopush import last_resort

    finals: list[bool] = []
    drive = last_resort._drive

    def spy(mover, state, box, found):  # type: ignore[no-untyped-def]
        drive(mover, state, box, found)
        finals.append(found[1] is None)

    monkeypatch.setattr(last_resort, "_drive", spy)
    scenario = _line(_DIRECT)
    plan = ReloPushPlanner(PlannerConfig()).plan(scenario, 30.0)
    assert isinstance(plan, Plan) and finals == [True]  # no final Dubins push
    assert plan.segments[-1].kind is SegmentKind.DELIVER
    report = validate_plan(scenario, plan)
    assert report.ok, report.problems[:3]
    cfg = PlannerConfig()
    errors = report.final_box_poses[:, :2] - scenario.goal_poses()[:, :2]
    assert np.all(np.hypot(errors[:, 0], errors[:, 1]) <= cfg.goal_tolerance - cfg.fit_safety)


# seed-57 random_9 #21: b5 (top right) has no relocation while b6 sits on its way
_BLOCKED = (
    "mo:b1,3.5582662244780416,2.0932701238285647,0.0,4;b2,0.6415854106720693,2.4241684400"
    "22873,0.0,4;b3,1.5789590237262994,1.9352358045263789,0.0,4;b4,2.983657054024559,2.00"
    "5043344169111,0.0,4;b5,3.59440099480727,4.45602628647953,0.0,4;b6,2.8561172695571506"
    ",4.661623877615091,0.0,4;b7,3.6437480462652814,1.026592086904241,0.0,4;b8,1.60130507"
    "56298801,4.408106608364043,0.0,4;b9,3.2324352149976123,3.085202395665354,0.0,4!robot"
    ":2.364223282549151,2.6318455835924794,1.6259288860729324!goal:d1,0.9717186993560392,"
    "0.761827102107669,0.0,4;d2,2.0512420679977517,0.9390135198801103,0.0,4;d3,2.48449983"
    "6872487,4.286206567994146,0.0,4;d4,0.37012331988844654,1.7169223791183081,0.0,4;d5,0"
    ".3915440088213023,4.483228515753461,0.0,4;d6,1.5891918950569126,4.069993178216791,0."
    "0,4;d7,0.8175110702731994,3.945683983406637,0.0,4;d8,2.375706629527572,4.80998173962"
    "781,0.0,4;d9,3.2442495554296484,4.359487499522785,0.0,4!assign:b1,d1;b2,d2;b3,d3;b4,"
    "d4;b5,d5;b6,d6;b7,d7;b8,d8;b9,d9")


def test_a_box_without_a_relocation_gets_its_blocker_parked_first() -> None:
    import time

    from planners.relopush.episode import Mover
    from planners.relopush.last_resort import _relocation, clearing_parkings

    scenario = _line(_BLOCKED)
    planner = ReloPushPlanner(PlannerConfig())
    state = planner._setup(scenario)
    mover = Mover(scenario, planner.config, time.perf_counter() + 60.0)
    sides = planner._goal_sides
    assert _relocation(mover, state, sides, 4, ()) is None
    assert _relocation(mover, state, sides, 4, (), without=5) is not None
    options = list(clearing_parkings(mover, state, sides, [4]))
    assert options and {o.keywords["box"] for o in options} == {5}  # b6, the nearest
