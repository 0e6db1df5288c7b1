"""The transit mission in process: Pareto references, foraging flight, the pop-up threat."""

import math
from dataclasses import replace

import pytest

from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.runner import run_transit


def without_timing(result):
    d = result.to_dict()
    d.pop("timing")
    return d


def test_the_builtin_transit_arrives_within_the_turn_limit_and_avoids_the_popup():
    scenario = load_scenario("transit")
    result = run_transit(scenario)
    assert all(result.arrived) and result.steps < scenario.transit.max_steps
    assert result.turn_violations == 0
    assert result.min_separation > 0.5
    popup = result.popup
    assert popup["detected_step"] is not None and popup["detected_step"] >= popup["appears_step"]
    assert popup["avoided"] and result.replanned_paths is not None
    assert result.team_survival == pytest.approx(math.prod(result.survival))
    assert 0 < result.team_survival < 1
    assert without_timing(run_transit(scenario)) == without_timing(result)  # same seed, same flight


def test_the_popup_moves_the_reference_paths_off_the_threat():
    scenario = load_scenario("transit")
    event = scenario.transit.popup
    result = run_transit(scenario)
    centre = (event.centre[0] + 1, event.centre[1] + 1)  # results are 1-based

    def nearest(paths):
        return min(math.dist(centre, cell) for path in paths for cell in path)

    assert nearest(result.reference_paths) < event.radius  # the offline plan crossed it
    assert nearest(result.replanned_paths) > event.radius  # the replan keeps clear
    never = replace(scenario, transit=replace(scenario.transit, popup=None))
    calm = run_transit(never)
    assert calm.replanned_paths is None and calm.popup == {"scheduled": False}
    assert all(calm.arrived) and calm.turn_violations == 0


def test_a_search_only_scenario_has_no_transit_to_fly():
    with pytest.raises(ValueError, match="scenario default has no transit: section"):
        run_transit(load_scenario("default"))


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda t: t.update(goals=[[49, 42]]), "transit.goals: must list one goal cell per vehicle (4)"),
        (lambda t: t.update(lambdas=[0.5, 0.5, 1.0, 0.2]), "transit.lambdas[2]: must be in (0, 1)"),
        (lambda t: t["popup"].pop("step"), "transit.popup.step: is required"),
        (
            lambda t: t["hostile"][0].update(radius=-1),
            "transit.hostile[0].radius: must be from 0.1 to 8000 cells, got -1",
        ),
        (lambda t: t["hostile"][0].update(radius=1e-320), "transit.hostile[0].radius: must be from 0.1 to 8000 cells"),
        (lambda t: t["hostile"][0].update(intensity=1e308), "transit.hostile[0].intensity: must be at least 0 and at"),
        (lambda t: t["popup"].update(intensity=0), "transit.popup.intensity: must be above 0 and at most 100"),
        (
            lambda t: t["popup_areas"][1].update(probability=2),
            "transit.popup_areas[1].probability: must be a probability",
        ),
        (
            lambda t: t["hostile"][1].update(centre=[80, 3]),
            "transit.hostile[1].centre: (80, 3) is outside the 50x50 grid",
        ),
        (lambda t: t["dubins"].update(min_turn_radius=0), "transit.dubins.min_turn_radius: must be positive"),
        (lambda t: t.update(wind=3), "transit.wind: unknown field"),
        (lambda t: t.update(foraging={"k_r": -1}), "transit.foraging.k_r: must be >= 0, got -1"),
        (lambda t: t.update(foraging={"r_s": 0}), "transit.foraging.r_s: must be positive"),
        (lambda t: t.update(foraging={"gain": 2}), "transit.foraging.gain: unknown field (allowed: arrival_radius"),
        (lambda t: t.update(foraging={"k_f": "big"}), "transit.foraging.k_f: must be a finite number"),
    ],
)
def test_bad_transit_sections_name_the_field(change, expected):
    doc = scenario_to_dict(load_scenario("transit"))
    change(doc["transit"])
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc, "ingress.yaml")
    assert expected in str(info.value)


def test_the_transit_section_round_trips():
    scenario = load_scenario("transit")
    assert parse_scenario(scenario_to_dict(scenario)).transit == scenario.transit
    assert load_scenario("default").transit is None


def test_the_scenario_sets_foraging_gains_and_sensing_errors_are_seeded():
    from uav_coop.sim.transit.planning import transit_foraging

    doc = scenario_to_dict(load_scenario("transit"))
    doc["transit"]["foraging"] = {"k_r": 0.0, "sensing_sigma": 0.2}
    scenario = parse_scenario(doc, "noisy.yaml")
    assert parse_scenario(scenario_to_dict(scenario)).transit == scenario.transit
    config = transit_foraging(scenario.transit)
    assert (config.k_r, config.sensing_sigma, config.k_p) == (0.0, 0.2, 0.02)  # the rest: defaults
    noisy = run_transit(scenario)
    assert without_timing(noisy) == without_timing(run_transit(scenario))  # same seed, same flight
    assert noisy.trajectories != run_transit(replace(scenario, seed=5)).trajectories
    assert noisy.turn_violations == 0


def test_teammates_over_lossy_links_fly_from_what_got_through():
    from uav_coop.comms.channels import CommsSpec
    from uav_coop.planning.dubins import Pose
    from uav_coop.sim.radio import TransitReport
    from uav_coop.sim.transit.agent import OLFO_MAX_STEPS, TransitAgent
    from uav_coop.sim.transit.planning import transit_foraging
    from uav_coop.studies.transit_study import bursty

    scenario = load_scenario("transit")
    perfect = run_transit(scenario, comms=CommsSpec(), teammates="olfo")
    as_default = without_timing(run_transit(scenario))
    # perfect links: every UAV sees the truth, whatever its policy
    assert {**without_timing(perfect), "teammates": None} == {**as_default, "teammates": None}
    lossy = CommsSpec(range=15.0, gilbert_elliott=bursty(0.5))
    a = run_transit(scenario, comms=lossy, teammates="naive")
    assert without_timing(a) == without_timing(run_transit(scenario, comms=lossy, teammates="naive"))
    assert 0 < a.messages["delivered"] < a.messages["sent"]
    assert a.messages["sent"] == a.messages["delivered"] + sum(
        v for k, v in a.messages.items() if k.startswith("dropped_")
    )
    assert a.trajectories != perfect.trajectories and a.turn_violations == 0
    deaf = run_transit(scenario, comms=CommsSpec(range=0.1), teammates="naive")
    assert deaf.messages["delivered"] == 0 and all(deaf.arrived)

    # the views: naive keeps the last report, OLFO flies it on straight, capped
    def view_of_1(policy: str, now: int) -> Pose:
        agent = TransitAgent(0, scenario, [(0, 7), (5, 7)], transit_foraging(scenario.transit), policy)
        agent.receive(TransitReport(1, 3, Pose(5.0, 1.0, 0.0), False, None))
        agent.observe(now, agent.flyer.pose, False, None)
        return agent.team()[1].pose

    assert view_of_1("naive", 7) == Pose(5.0, 1.0, 0.0)
    assert view_of_1("olfo", 7) == Pose(7.0, 1.0, 0.0)  # 4 steps at 0.5
    assert view_of_1("olfo", 3 + 10 * OLFO_MAX_STEPS).x == pytest.approx(5.0 + 0.5 * OLFO_MAX_STEPS)
    with pytest.raises(ValueError, match="teammates must be naive or olfo"):
        run_transit(scenario, teammates="psychic")


def test_with_a_ground_station_the_replan_travels_over_its_links():
    from uav_coop.comms.channels import CommsSpec
    from uav_coop.model import GroundSpec

    scenario = load_scenario("transit")
    # a perfect station: the report goes up in the detection step, the plan comes down in the next
    perfect = run_transit(replace(scenario, ground=GroundSpec((24, 24), CommsSpec())))
    popup = perfect.popup
    assert popup["replanned_step"] == popup["detected_step"]
    assert popup["adopted_step"] == [popup["detected_step"] + 1] * 4
    assert popup["avoided"] and all(perfect.arrived) and perfect.turn_violations == 0
    # a lossy station: some UAV's first plan packet is lost; the station keeps sending the
    # current plan, so the UAV takes it from a later packet
    late = None
    for seed in range(20):
        flight = run_transit(replace(scenario, seed=seed, ground=GroundSpec((24, 24), CommsSpec(loss=0.5))))
        first = flight.popup["replanned_step"] + 1
        if any(step is not None and step > first for step in flight.popup["adopted_step"]):
            late = flight
            break
    assert late is not None, "no seed lost a first plan packet"
    assert all(step is not None for step in late.popup["adopted_step"])  # every UAV got the plan
    assert late.popup["replanned_step"] >= late.popup["detected_step"]
    assert late.turn_violations == 0 and all(late.arrived)
    # without a station the news is everybody's at once
    assert run_transit(scenario).popup["adopted_step"] == [popup["detected_step"]] * 4


def test_a_uav_that_starts_at_its_goal_has_arrived_at_step_0():
    scenario = load_scenario("transit")
    goals = list(scenario.transit.goals)
    goals[0] = scenario.public.vehicles[0].start
    result = run_transit(replace(scenario, transit=replace(scenario.transit, goals=tuple(goals))))
    assert result.arrived[0] and result.arrival_step[0] == 0 and result.path_length[0] == 0
    assert all(result.arrived) and result.turn_violations == 0
