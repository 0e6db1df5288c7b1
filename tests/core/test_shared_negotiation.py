"""Agents in one process share a team negotiation when their inputs agree
(uav_coop.search.planner_api.SharedNegotiation): the same plans as each planning alone,
so the same mission, with less work; stateful planners and differing views plan alone."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_coop.scenario import border_team, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planner_api import SharedNegotiation, TeamView, VehicleState
from uav_coop.search.planners import MPPPPlanner, create_planner
from uav_coop.sim.mission import Mission
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import LocalTeam, fly


def team_view(public, step: int, sensed: list[tuple[int, int]]) -> TeamView:
    belief = SearchBelief(public.peaks, public.width, public.height)
    for cell in sensed:
        belief.sense(cell, None)
    vehicles = tuple(VehicleState(i, v.start, v.heading) for i, v in enumerate(public.vehicles))
    return TeamView(step, belief, vehicles)


@pytest.mark.parametrize("name", ["ppp", "mppp"])
def test_equal_views_share_one_negotiation_and_get_each_agents_own_plan(name):
    public = load_scenario("default").public
    shared = SharedNegotiation()
    planners = [create_planner(name, public) for _ in public.vehicles]
    sensed = [(3, 4), (10, 10), (40, 36)]
    for i, planner in enumerate(planners):
        alone = create_planner(name, public).plan_for(team_view(public, 5, sensed), i)
        assert shared.plan_for(planner, team_view(public, 5, sensed), i) == alone
    assert shared.shared >= len(planners) - 2  # at most two negotiations for four agents


def test_views_that_differ_in_a_cell_or_a_step_are_planned_alone():
    public = load_scenario("default").public
    shared = SharedNegotiation()
    planner = create_planner("mppp", public)
    first = shared.plan_for(planner, team_view(public, 5, [(3, 4)]), 0)
    other = shared.plan_for(planner, team_view(public, 5, [(3, 5)]), 1)
    later = shared.plan_for(planner, team_view(public, 6, [(3, 4)]), 2)
    assert shared.shared == 0
    assert other == create_planner("mppp", public).plan_for(team_view(public, 5, [(3, 5)]), 1)
    assert later == create_planner("mppp", public).plan_for(team_view(public, 6, [(3, 4)]), 2)
    assert first.vehicle_id == 0


def test_a_stateful_subclass_of_a_stateless_planner_plans_alone():
    class Counting(MPPPPlanner):  # keeps state between calls: never shared
        calls = 0

        def plan_for(self, view, vehicle_id):
            type(self).calls += 1
            return super().plan_for(view, vehicle_id)

    public = load_scenario("default").public
    shared = SharedNegotiation()
    for i in range(4):
        shared.plan_for(Counting(public), team_view(public, 1, [(0, 0)]), i)
    assert Counting.calls == 4 and shared.shared == 0


def mission_doc(scenario, share: bool) -> dict:
    mission = Mission(scenario)
    fly(mission, LocalTeam(mission, share_negotiation=share))
    return comparable(mission.result().to_dict())


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    m=st.integers(2, 6),
    seed=st.integers(0, 10**6),
    planner=st.sampled_from(["ppp", "mppp", "horizon"]),
    links=st.sampled_from(["default", "lossy"]),
)
def test_a_mission_flown_with_shared_negotiations_is_the_mission_flown_alone(m, seed, planner, links):
    doc = scenario_to_dict(load_scenario(links))
    doc.update(vehicles=border_team(doc["grid"]["width"], doc["grid"]["height"], m), k_max=40, seed=seed)
    doc["planner"] = planner
    scenario = parse_scenario(doc, "<test>")
    assert mission_doc(scenario, share=True) == mission_doc(scenario, share=False)


def test_perfect_links_share_and_the_work_falls():
    doc = scenario_to_dict(load_scenario("default"))
    doc.update(vehicles=border_team(50, 50, 8), k_max=30)
    scenario = parse_scenario(doc, "<test>")
    mission = Mission(scenario)
    team = LocalTeam(mission)
    fly(mission, team)
    assert team.negotiation is not None
    steps = mission.result().to_dict()["steps"]
    assert team.negotiation.shared >= steps * (8 - 2)  # at most two negotiations a step, of eight
