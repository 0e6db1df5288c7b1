"""Ingress then search, and the transit phase's parts (world, agent, station) on their own."""

import math
from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop import protocol
from uav_coop.planning.dubins import Pose
from uav_coop.planning.pareto import ParetoConfig
from uav_coop.scenario import load_scenario
from uav_coop.sim.mission import search_scenario
from uav_coop.sim.radio import ReportHeader, Threat, TransitReport
from uav_coop.sim.runner import run_ingress, run_mission, run_transit
from uav_coop.sim.transit.agent import TransitAgent
from uav_coop.sim.transit.planning import offline_plan, popup_threat, transit_foraging, wire_pose
from uav_coop.sim.transit.station import TransitStation
from uav_coop.sim.transit.world import TransitWorld


def test_the_default_ingress_finds_every_target_within_the_turn_limit_and_avoids_the_popup():
    scenario = load_scenario("ingress")
    result = run_ingress(scenario)
    transit = result.transit
    assert transit is not None
    assert all(transit["arrived"]) and transit["turn_violations"] == 0
    popup = transit["popup"]
    assert popup["detected_step"] is not None and popup["avoided"]
    assert popup["closest_after_detection"] > popup["radius"]
    # the station replanned from a report that travelled; every UAV took the plan later
    assert popup["replanned_step"] >= popup["detected_step"]
    assert all(a is not None and a > popup["replanned_step"] for a in popup["adopted_step"])
    # the detector radios the threat at once; the others from the step after they took the plan
    knew, detector = popup["knew_step"], popup["detected_by"]
    assert knew[detector] == popup["detected_step"] and popup["avoidance_latency_steps"][detector] == 0
    for k, adopted in enumerate(popup["adopted_step"]):
        if k != detector:
            assert knew[k] == adopted + 1 and popup["avoidance_latency_steps"][k] == adopted + 1 - knew[detector]
    assert result.all_found and result.credits == result.max_credits
    # the search starts at the ingress points (the transit goals)
    goals = [[x + 1, y + 1] for x, y in scenario.transit.goals]
    assert [t[0][:2] for t in result.trajectories] == goals
    assert result.mission_dict() == run_ingress(scenario).mission_dict()  # same seed, same mission
    other = run_ingress(replace(scenario, seed=3)).mission_dict()
    assert other["transit"]["trajectories"] != result.mission_dict()["transit"]["trajectories"]


def test_search_scenario_starts_at_the_ingress_points_with_the_public_headings():
    scenario = load_scenario("ingress")
    search = search_scenario(scenario)
    assert search.transit is None
    assert [v.start for v in search.public.vehicles] == list(scenario.transit.goals)
    assert [v.heading for v in search.public.vehicles] == [v.heading for v in scenario.public.vehicles]
    with pytest.raises(ValueError, match="has no transit"):
        search_scenario(load_scenario("default"))


def test_a_uav_that_never_reached_the_search_area_takes_no_part():
    scenario = load_scenario("default")
    starts = {0: None, 1: ((30, 30), 2)}
    result = run_mission(scenario, starts=starts, with_bounds=False)
    assert all(p == result.trajectories[0][0] for p in result.trajectories[0])  # never moves
    assert result.trajectories[0][0][:2] == [1, 1]
    assert result.trajectories[1][0] == [31, 31, 90]
    assert 0 not in {t["found_by"] for t in result.targets}
    with pytest.raises(ValueError, match="takes no starts"):
        run_mission(scenario, starts=starts, mode="shared")


def test_the_world_saturates_a_turn_beyond_the_limit_and_flies_on_without_a_command():
    scenario = load_scenario("transit")
    config = transit_foraging(scenario.transit)
    world = TransitWorld(scenario, config)
    start = world.poses[0]
    world.advance({0: 10.0, 1: -math.inf})  # UAVs 2, 3: no command
    assert world.clamped_turns == 2
    assert math.remainder(world.poses[0].theta - start.theta, 2 * math.pi) == pytest.approx(config.max_turn)
    assert world.poses[1].theta == world.tracks[1][0].theta  # a non-finite turn: straight on
    assert world.poses[2].theta == world.tracks[2][0].theta
    assert world.poses[2].x == pytest.approx(world.tracks[2][0].x + config.speed)
    assert world.turn_violations() == 0 and world.step == 2


def test_the_sensor_sees_the_popup_only_once_it_appeared_and_within_range():
    scenario = load_scenario("transit")
    event = scenario.transit.popup
    world = TransitWorld(scenario, transit_foraging(scenario.transit))
    near = Pose(event.centre[0] + event.detect_range - 0.5, event.centre[1], 0.0)
    world.poses[1] = near
    world.step = event.step - 1
    assert world.sense() == [None] * 4 and world.detected_step is None
    world.step = event.step
    assert world.sense() == [None, popup_threat(scenario.transit), None, None]
    assert (world.detected_step, world.detected_by) == (event.step, 1)
    world.arrived[1] = True  # an arrived UAV senses nothing
    assert world.sense() == [None] * 4


def test_the_station_replans_once_from_the_poses_it_heard():
    scenario = load_scenario("transit")
    threat = popup_threat(scenario.transit)
    station = TransitStation(scenario, ParetoConfig())
    moved = Pose(10.2, 7.9, 0.0)
    assert station.receive(TransitReport(0, 5, moved, False, None), 5) is None
    assert station.receive(TransitReport(3, 4, Pose(1.0, 1.0, 0.0), True, None), 5) is None  # arrived: out
    update = station.receive(TransitReport(1, 5, Pose(12.0, 19.0, 0.0), False, threat), 5)
    assert update is not None and update.revision == 1 and update.planned_step == 5
    assert sorted(update.paths) == [0, 1, 2] and update.threats == (threat,)
    assert update.paths[0][0] == (10, 8) and update.paths[1][0] == (12, 19)
    assert update.paths[2][0] == scenario.public.vehicles[2].start  # never heard: its start
    assert update.paths[0][-1] == scenario.transit.goals[0]
    again = station.receive(TransitReport(2, 6, Pose(3.0, 30.0, 0.0), False, threat), 6)
    assert again is None and station.plan is update


def test_an_agent_takes_a_newer_plan_and_its_threat_once():
    scenario = load_scenario("transit")
    threat = popup_threat(scenario.transit)
    plan = offline_plan(scenario)
    agent = TransitAgent(0, scenario, plan.paths[0], transit_foraging(scenario.transit), "naive")
    agent.observe(1, agent.flyer.pose, False, None)
    station = TransitStation(scenario, ParetoConfig())
    update = station.receive(TransitReport(1, 1, Pose(2.0, 19.0, 0.0), False, threat), 1)
    before = agent.knows.copy()
    agent.receive_plan(update, 2)
    assert agent.revision == 1 and agent.adopted == 2 and agent.told
    assert agent.knows.max() > before.max()
    assert agent.flyer.reference.points[0].tolist() == [agent.flyer.pose.x, agent.flyer.pose.y]
    knows = agent.knows.copy()
    agent.receive_plan(update, 3)  # the same plan again: nothing changes
    assert agent.adopted == 2 and (agent.knows == knows).all()
    assert abs(agent.decide()) <= transit_foraging(scenario.transit).max_turn


@given(st.floats(0.0, 60.0), st.floats(0.0, 60.0), st.floats(-4.0, 4.0))
def test_the_wire_round_trip_is_idempotent_on_the_grid(x, y, theta):
    once = wire_pose(Pose(x, y, theta))
    assert wire_pose(once) == once
    assert abs(once.x - x) <= 1e-14 * max(1.0, x) and once.theta == theta


def test_transit_sizes_grow_with_what_they_carry():
    assert protocol.transit_report_size(True) == protocol.transit_report_size(False) + 32
    small = protocol.ground_report_size([], protocol.PlanShape(1, 2, 1))
    large = protocol.ground_report_size([], protocol.PlanShape(1, 3, 1))
    assert large == small + 8 and small > protocol.ground_report_size([])


def test_transit_without_a_station_still_flies_in_process():
    result = run_transit(load_scenario("transit"))
    assert result.popup["replanned_step"] == result.popup["detected_step"]
    grid = Threat((1.0, 2.0), 0.1, 2.0).grid(5, 5)
    assert grid[1, 2] == pytest.approx(0.1) and grid.max() == grid[1, 2] and grid[4, 4] < grid[2, 2]


def test_the_pareto_set_holds_the_scenarios_plan_or_one_that_dominates_it():
    from uav_coop.planning.pareto import dominates
    from uav_coop.sim.transit.planning import pareto_set

    scenario = load_scenario("ingress")
    front, solved = pareto_set(scenario, 6)
    assert solved == 6 and front
    assert not any(dominates(a.objectives, b.objectives) for a in front for b in front)
    flown = offline_plan(scenario)
    assert any(
        list(s.objectives) == pytest.approx(list(flown.objectives)) or dominates(s.objectives, flown.objectives)
        for s in front
    )
    with pytest.raises(ValueError, match="count must be >= 1"):
        pareto_set(scenario, 0)


@pytest.mark.parametrize("control", [math.nan, math.inf, -1, 8, 2.5])
def test_the_engine_refuses_a_bad_search_command_counts_it_and_the_mission_goes_on(control):
    """The engine is the trust boundary: a heading that is not 0..7 (NaN, inf, a fraction) is
    refused by name and counted, never applied, and the UAV simply missed that step."""
    from uav_coop.sim.mission import Mission

    mission = Mission(load_scenario("default"))
    start = mission.begin_step()
    for obs in start.observations:
        assert mission.offer_radio(obs.uav, None, ReportHeader(obs.uav, 0, 0, (obs.cell,), 0)) is None
    assert mission.offer_radio(0, None, ReportHeader(0, 1, 0, (), 0)) == "a second message"
    mission.relay()
    assert mission.command(0, 0, control) == "heading not in 0..7"
    assert mission.command(1, 5, 2) == "not this step"
    assert mission.command(9, 0, 2) == "not a live UAV"
    assert mission.command(1, 0, 2) is None
    before = dict(mission.world.states)
    mission.advance()
    assert mission.late_commands == 3 and mission.late_radio == 1
    assert mission.refused[("command", "heading not in 0..7")] == 1
    assert mission.world.states[1].heading == 2 and mission.world.states[0].heading == before[0].heading
    assert not mission.lost  # one missed step is not max_missed
