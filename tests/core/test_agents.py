"""Agents, channels and the relay: the distributed mission in process."""

import math
from dataclasses import replace

import numpy as np
import pytest

from uav_coop.comms.channels import DROP_LOSS, DROP_RANGE, CommsSpec, Transmission
from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.agent import Agent
from uav_coop.sim.mission import Mission
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.runner import LocalTeam, run_mission
from uav_coop.sim.runner import fly as run_steps
from uav_coop.studies import montecarlo as mc


@pytest.mark.parametrize("planner", ["es", "ppp", "mppp"])
def test_agents_under_perfect_links_fly_the_shared_mission(planner):
    base = load_scenario("default")
    scenarios = [base] + [mc.configuration_scenario(base, mc.MonteCarloConfig(seed=5), i, 1.0) for i in range(2)]
    for s in scenarios:
        shared = run_mission(s, planner, mode="shared", with_bounds=False)
        agents = run_mission(s, planner, mode="agents", with_bounds=False)
        assert agents.trajectories == shared.trajectories
        assert agents.targets == shared.targets and agents.steps == shared.steps
        totals = agents.messages["totals"]
        assert totals["sent"] == totals["delivered"] > 0


def fly(scenario, steps):
    """``steps`` steps of the mission in process, watching what every agent observed and
    received (with the true distance of every delivery: these links have no delay, so the
    positions at delivery are those at sending)."""
    mission = Mission(scenario)
    n = mission.n
    own = {i: set() for i in range(n)}
    received = {i: [] for i in range(n)}
    distances = []

    def watch(start, got):
        positions = mission.positions()
        for obs in start.observations:
            own[obs.uav].add(obs.cell)
        for receiver, reports in got.to_uav.items():
            received[receiver] += reports
            distances.extend(math.dist(positions[r.sender], positions[receiver]) for r in reports)

    team = LocalTeam(mission, observer=watch)
    run_steps(mission, team, max_steps=steps)
    return team.agents, mission, own, received, distances


@pytest.mark.parametrize("comms", [CommsSpec(loss=1.0), CommsSpec(range=12.0), CommsSpec(range=20.0, loss=0.4)])
def test_an_agent_knows_only_its_own_readings_and_what_it_received(comms):
    s = replace(load_scenario("default"), comms=comms)
    agents, _, own, received, _ = fly(s, 60)
    for agent in agents:
        i = agent.vehicle_id
        heard = {cell for report in received[i] for cell, _ in report.sensed}
        expected = np.zeros((50, 50), bool)
        for x, y in own[i] | heard:
            expected[x, y] = True
        np.testing.assert_array_equal(agent.belief.visited, expected)
        for j, state in agent.team.items():  # teammates' states: from received reports only
            if j != i:
                from_reports = [r for r in received[i] if r.sender == j]
                start = s.public.vehicles[j].start
                assert state.cell == (from_reports[-1].cell if from_reports else start)


def test_no_message_crosses_a_link_longer_than_the_range():
    radius = 12.0
    s = replace(load_scenario("default"), comms=CommsSpec(range=radius))
    _, mission, _, _, distances = fly(s, 80)
    assert distances and max(distances) <= radius
    totals = mission.totals()
    assert totals["dropped_range"] > 0
    assert totals["sent"] == totals["delivered"] + totals["dropped_range"] == 80 * 4 * 3
    assert totals["delivered"] == len(distances)


def test_receiver_counts_gaps_ignores_duplicates_and_uses_late_news_without_rolling_back():
    pub = load_scenario("default").public
    agent = Agent(pub, 0, "mppp")

    def report(seq, step, cell):
        return TeamReport(sender=1, seq=seq, step=step, cell=cell, heading=2, sensed=((cell, None),))

    assert agent.receive(report(0, 0, (49, 0)))
    assert agent.receive(report(3, 3, (46, 3)))  # seq 1 and 2 lost
    assert not agent.receive(report(3, 3, (46, 3)))  # duplicate
    stats = agent.reception[1]
    assert (stats.received, stats.gaps, stats.duplicates, stats.reordered) == (2, 2, 1, 0)
    before = agent.belief.visited.copy()
    assert not agent.receive(report(3, 3, (46, 3)))  # a duplicate changes nothing
    np.testing.assert_array_equal(agent.belief.visited, before)
    assert agent.receive(report(2, 2, (47, 2)))  # delayed, overtaken: still news
    assert (stats.received, stats.gaps, stats.duplicates, stats.reordered) == (3, 1, 2, 1)
    assert agent.belief.visited[47, 2]  # its reading counts ...
    assert agent.team[1].cell == (46, 3)  # ... but it does not roll the teammate back
    assert not agent.receive(report(2, 2, (47, 2)))  # and it is a duplicate the second time
    with pytest.raises(ValueError, match="unknown sender"):
        agent.receive(replace(report(9, 9, (1, 1)), sender=0))


def test_bernoulli_loss_rate_and_per_link_determinism():
    spec = CommsSpec(loss=0.3)
    msg = Transmission(0, 1, 0, 1.0)
    link = spec.link(42, 0, 1)
    outcomes = np.array([link.transmit(msg).dropped == DROP_LOSS for _ in range(20000)])
    assert abs(outcomes.mean() - 0.3) < 3 * math.sqrt(0.3 * 0.7 / 20000)
    again = spec.link(42, 0, 1)
    assert [again.transmit(msg).dropped for _ in range(500)] == [DROP_LOSS if o else None for o in outcomes[:500]]
    other = spec.link(42, 1, 0)  # the reverse link has its own stream
    assert [other.transmit(msg).dropped for _ in range(500)] != [DROP_LOSS if o else None for o in outcomes[:500]]


def test_disk_range_is_inclusive():
    link = CommsSpec(range=5.0).link(0, 0, 1)
    assert link.transmit(Transmission(0, 1, 0, 5.0)).delivered
    assert link.transmit(Transmission(0, 1, 0, 5.0001)).dropped == DROP_RANGE


def test_comms_section_is_validated():
    doc = scenario_to_dict(load_scenario("default"))
    doc["comms"] = {"range": -3, "loss": 1.5}
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc)
    assert "comms.range: must be positive, got -3" in str(info.value)
    assert "comms.loss: must be a probability in [0, 1], got 1.5" in str(info.value)
    doc["comms"] = {"range": 15, "loss": 0.2}
    assert parse_scenario(doc).comms == CommsSpec(15.0, 0.2)
    doc["comms"] = {"range": None}
    assert parse_scenario(doc).comms.perfect


def test_shared_mode_refuses_lossy_links():
    s = replace(load_scenario("default"), comms=CommsSpec(loss=0.5))
    with pytest.raises(ValueError, match="perfect communication"):
        run_mission(s, mode="shared")
    result = run_mission(s, with_bounds=False)  # auto: agents
    assert result.messages["totals"]["dropped_loss"] > 0
