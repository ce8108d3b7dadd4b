"""The merged-rounds pass: both graphs' entries and single-edge deliveries."""

from __future__ import annotations

import time

import numpy as np

from planners import Plan, PlannerConfig, ReloPushPlanner
from planners.relopush.driver import SearchPass
from planners.relopush.episode import Mover
from planners.relopush.planner import direct_edges
from planners.validate import validate_plan
from relopush_gym.tasks.scenario import Scenario

# seed-9 random_5 #20: b5 lies 0.34 m from the bottom wall; at the start its only paths are
# in the extended graph, and the cheapest one needs b4 as a blocker that cannot be placed,
# while the direct push b5 -> d5 (0.14 m longer) works. Once the other boxes are delivered,
# b5 has no path at all.
_LINE = ("mo:b1,3.258529292837837,1.6285016912043866,0.0,4;b2,2.0346887545591628,"
         "3.4212278048838742,0.0,4;b3,1.753719863601742,2.7852239776490957,0.0,4;b4,"
         "3.161277877544911,3.002500184404086,0.0,4;b5,1.7954891150623458,0.48857309012112204,"
         "0.0,4!robot:1.252968430978959,0.5180553872614029,-2.4470223738210555!goal:d1,"
         "1.025508023478849,1.8198427704093625,0.0,4;d2,0.5159210063874253,1.8317976232690931,"
         "0.0,4;d3,3.002730431889471,0.8971967062416422,0.0,4;d4,1.6074506730566096,"
         "0.6214117633573462,0.0,4;d5,2.421626098142668,1.1353988204612604,0.0,4!assign:b1,d1;"
         "b2,d2;b3,d3;b4,d4;b5,d5")


def _scenario() -> Scenario:
    from relopush_gym.tasks.instances import parse_line
    from relopush_gym.tasks.scenario import fit_goals

    return fit_goals(parse_line(_LINE))


def test_the_merged_pass_runs_before_the_relocation_pass_and_can_be_switched_off() -> None:
    assert ReloPushPlanner(PlannerConfig()).passes()[-2] == SearchPass(park=True, merged=True)
    without = ReloPushPlanner(PlannerConfig(merged_rounds=False)).passes()
    assert all(not p.merged for p in without) and len(without) == 5
    assert ReloPushPlanner(PlannerConfig(paper_mode=True)).passes() == [SearchPass()]


def test_direct_edges_offer_the_single_push_that_the_cheapest_path_avoids() -> None:
    scenario = _scenario()
    planner = ReloPushPlanner(PlannerConfig())
    state = planner._setup(scenario)
    mover = Mover(scenario, planner.config, time.perf_counter() + 30.0)
    graph = planner._graph(mover, state, True)  # the extended graph of the first round
    r = list(graph.remaining).index(4)
    cheapest = graph.delivery_path(r, 0, 0)
    assert len(cheapest) == 3 and int(graph.owner[cheapest[1]]) == 3  # via b4: a blocker
    direct = {tuple(v): ln for ln, rr, v in direct_edges(graph) if rr == r}
    edge = (graph.box_vertex(r, 0), graph.goal_vertex(r, 0))
    assert edge in direct
    assert direct[edge] > graph.cost_matrix(r)[0, 0]
    for verts in direct:  # every offered edge is a real, startable side -> own-goal motion
        assert int(graph.owner[verts[0]]) == int(graph.owner[verts[1]]) == 4
        assert graph.is_goal[verts[1]] and not graph.is_goal[verts[0]]


def test_the_merged_pass_plans_what_every_earlier_pass_misses() -> None:
    scenario = _scenario()
    # the passes before the merged one (the relocation pass after it is off too)
    before = ReloPushPlanner(PlannerConfig(merged_rounds=False, relocation_search=False)
                             ).plan(scenario, 30.0)
    assert not before.success
    result = ReloPushPlanner(PlannerConfig()).plan(scenario, 30.0)
    assert isinstance(result, Plan), result
    report = validate_plan(scenario, result)
    assert report.ok, report.problems[:5]
    assert sorted(result.delivery_order) == [f"b{k}" for k in range(1, 6)]
    assert np.isfinite(result.metrics.total_length_m)
