"""Teammate estimation (Kalman + announced plan) and the OLFO policy of the agents."""

import math
from dataclasses import replace

import numpy as np
import pytest

from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
from uav_coop.estimation.teammates import EstimatorConfig, TeammateEstimator, TeammateModel
from uav_coop.scenario import load_scenario
from uav_coop.sim.agent import Agent
from uav_coop.sim.mission import Mission
from uav_coop.sim.runner import LocalTeam, run_mission
from uav_coop.sim.runner import fly as run_steps


def test_the_filter_tracks_a_straight_flyer_between_sparse_reports():
    """Reports every 4 steps of a UAV flying east at one cell per step, no plan: the
    filter's prediction beats holding the last report at every step in between."""
    est = TeammateEstimator((0, 10), 0, 50, 50, EstimatorConfig(max_extrapolation=10))
    for k in range(0, 24, 4):
        est.update(k, (k, 10), 0, ())
    errors_filter, errors_naive = [], []
    for k in range(21, 24):
        cell, heading = est.predict(k)
        errors_filter.append(math.dist(cell, (k, 10)))
        errors_naive.append(math.dist((20, 10), (k, 10)))
        assert heading == 0
    assert max(errors_filter) <= 1.0 < min(errors_naive) + 1e-9


def test_the_announced_plan_predicts_exactly_while_it_lasts_then_extrapolation_is_capped():
    plan = ((11, 11), (12, 12), (13, 13))
    est = TeammateEstimator((10, 10), 1, 50, 50, EstimatorConfig(max_extrapolation=2))
    est.update(0, (10, 10), 1, plan)
    assert [est.predict(k) for k in (0, 1, 2, 3)] == [((10, 10), 1), ((11, 11), 1), ((12, 12), 1), ((13, 13), 1)]
    far = [est.predict(k)[0] for k in (10, 20, 40)]
    assert far[0] == far[1] == far[2]  # no unbounded straight line past the plan
    assert math.dist(far[0], (13, 13)) <= 2 * math.sqrt(2) + 1
    corner = TeammateEstimator((48, 48), 1, 50, 50, EstimatorConfig(max_extrapolation=10))
    corner.update(0, (48, 48), 1, ((49, 49),))
    assert corner.predict(8)[0] == (49, 49)  # clamped to the grid
    est.update(0, (30, 30), 1, ())  # an older report than the newest is ignored... (same step: accepted)
    est.update(-1, (0, 0), 1, ())
    assert est.report_cell == (30, 30)


def lossy(seed=4):
    ge = GilbertElliottSpec(p_good_to_bad=0.2, p_bad_to_good=0.2, loss_good=0.0, loss_bad=1.0)
    return replace(load_scenario("default"), comms=CommsSpec(range=15.0, gilbert_elliott=ge), seed=seed)


def fly_and_score(scenario, policy, steps=120, max_gap=12):
    """The mission in process; per step, the error of every stale teammate's planned position
    against the truth (the UAV's estimate during a gap of at most ``max_gap`` steps since
    its last report: longer silences are beyond any prediction, and the Markov horizon)."""
    mission = Mission(scenario)
    own = {i: set() for i in range(mission.n)}
    heard = {i: set() for i in range(mission.n)}
    squared = []

    def score(start, got):
        positions = mission.positions()
        for obs in start.observations:
            own[obs.uav].add(obs.cell)
        for receiver, reports in got.to_uav.items():
            for report in reports:
                heard[receiver] |= {c for c, _ in report.sensed}
        for a in team.agents:
            for v in a.planning_view().vehicles:
                last = a.reception[v.vehicle_id].last_step if v.vehicle_id != a.vehicle_id else got.step
                if 0 <= last < got.step and got.step - last <= max_gap:
                    squared.append(math.dist(v.cell, positions[v.vehicle_id]) ** 2)

    team = LocalTeam(mission, teammates=TeammateModel(policy), observer=score)
    run_steps(mission, team, max_steps=steps)
    return team.agents, own, heard, math.sqrt(np.mean(squared))


def test_olfo_estimates_stale_teammates_better_than_the_naive_policy():
    _, _, _, rmse_naive = fly_and_score(lossy(), "naive")
    _, _, _, rmse_olfo = fly_and_score(lossy(), "olfo")
    assert rmse_olfo < 0.8 * rmse_naive  # measured: 4.8 vs 7.1 cells


@pytest.mark.parametrize("predicted_sites", [False, True])
def test_an_olfo_agent_still_knows_only_its_own_readings_and_what_it_received(predicted_sites):
    scenario = lossy(seed=8)
    pub = scenario.public
    agents, own, heard, _ = fly_and_score(scenario, "olfo", steps=80)
    for a in agents:
        expected = np.zeros((pub.width, pub.height), bool)
        for x, y in own[a.vehicle_id] | heard[a.vehicle_id]:
            expected[x, y] = True
        np.testing.assert_array_equal(a.belief.visited, expected)  # predictions never leak into it


def test_olfo_missions_are_deterministic_and_equal_naive_under_perfect_links():
    s = load_scenario("default")
    naive = run_mission(s, "mppp", with_bounds=False, mode="agents")
    olfo = run_mission(s, "mppp", with_bounds=False, mode="agents", teammates=TeammateModel("olfo"))
    assert olfo.trajectories == naive.trajectories  # nobody is ever stale
    a = run_mission(lossy(), "mppp", with_bounds=False, teammates=TeammateModel("olfo"))
    b = run_mission(lossy(), "mppp", with_bounds=False, teammates=TeammateModel("olfo"))
    assert a.mission_dict() == b.mission_dict()
    with pytest.raises(ValueError, match="teammate policy must be one of naive, olfo"):
        TeammateModel("psychic")


def test_teammates_scenario_section_round_trips_and_names_bad_fields():
    from uav_coop.scenario import ScenarioError, parse_scenario, scenario_to_dict

    doc = scenario_to_dict(load_scenario("default"))
    doc["teammates"] = {"policy": "olfo", "thresholds": [2, 4, 8], "max_order": 3, "order": 1}
    model = parse_scenario(doc).teammates
    assert model == TeammateModel("olfo", (2.0, 4.0, 8.0), 3, 1)
    assert parse_scenario(scenario_to_dict(replace(load_scenario("default"), teammates=model))).teammates == model
    doc["teammates"] = {"policy": "psychic", "thresholds": [3, 2], "max_order": 0, "predicted_sites": "yes"}
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc)
    for expected in (
        "teammates.policy: must be one of naive, olfo, got str 'psychic'",
        "teammates.thresholds: must increase strictly, got [3, 2]",
        "teammates.max_order: must be at least 1, got 0",
        "teammates.predicted_sites: must be true or false, got str 'yes'",
    ):
        assert expected in str(info.value)
    doc["teammates"] = {"order": 3}
    with pytest.raises(ScenarioError, match=r"teammates.order: must be at most max_order \(2\), got 3"):
        parse_scenario(doc)


def test_belief_divergence_is_zero_on_perfect_links_and_grows_with_loss():
    from uav_coop.sim.results import belief_divergence

    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    a[0, 0] = a[1, 1] = True
    b[1, 1] = b[2, 2] = True
    # union 3 cells; a misses 1, b misses 1: gap 1/3; pair: xor 2 / or 3
    assert belief_divergence([a, b]) == pytest.approx((2 / 3, 1 / 3))
    assert belief_divergence([a, a.copy()]) == (0.0, 0.0)
    perfect = run_mission(load_scenario("default"), "mppp", with_bounds=False, mode="agents")
    assert perfect.beliefs["divergence_max"] == 0.0 and perfect.beliefs["knowledge_gap_mean"] == 0.0
    bad = run_mission(lossy(), "mppp", with_bounds=False)
    assert 0.0 < bad.beliefs["knowledge_gap_mean"] < 1.0
    assert len(bad.beliefs["knowledge_gap_series"]) == bad.to_dict()["vehicles"][0]["trajectory"].__len__() - 1


def test_a_resend_window_repeats_recent_readings_so_short_bursts_lose_nothing():
    pub = load_scenario("default").public
    sender = Agent(pub, 1, "mppp", {}, TeammateModel(), resend_window=3)
    receiver = Agent(pub, 0, "mppp")
    reports = [sender.observe(k, (40 - k, 0), 4, None) for k in range(5)]
    assert [c for c, _ in reports[4].sensed] == [(38, 0), (37, 0), (36, 0)]  # the last 3 steps
    receiver.observe(0, (0, 0), 0, None)
    receiver.receive(reports[1])  # reports 2 and 3 are lost in a burst ...
    receiver.receive(reports[4])  # ... and report 4 repeats their readings
    for k in range(5):
        assert receiver.belief.visited[40 - k, 0]
    assert receiver.reception[1].gaps == 3  # seq 0, 2, 3 never arrived; their cells did (but 0's)
    with pytest.raises(ValueError, match="resend_window must be at least 0"):
        Agent(pub, 0, "mppp", resend_window=-1)


def test_resend_window_in_scenarios_and_missions():
    from uav_coop.scenario import ScenarioError, parse_scenario, scenario_to_dict

    doc = scenario_to_dict(load_scenario("lossy"))
    doc["radio"] = {"resend_window": 12}
    s = parse_scenario(doc)
    assert s.resend_window == 12 and parse_scenario(scenario_to_dict(s)).resend_window == 12
    windowed = run_mission(s, "mppp", with_bounds=False)
    plain = run_mission(load_scenario("lossy"), "mppp", with_bounds=False)
    assert windowed.beliefs["knowledge_gap_mean"] < plain.beliefs["knowledge_gap_mean"]
    doc["radio"] = {"resend_window": -2, "fec": 1}
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc)
    assert "radio.resend_window: must be at least 0, got -2" in str(info.value)
    assert "radio.fec: unknown field" in str(info.value)
