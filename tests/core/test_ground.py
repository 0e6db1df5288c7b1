"""The ground station: its scenario section, its link class, the repeater, and what the
UAVs learn through it."""

from dataclasses import replace

import pytest

from uav_coop.comms.channels import DROP_LOSS, DROP_RANGE, CommsSpec, DelaySpec, GilbertElliottSpec
from uav_coop.model import GroundSpec
from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.agent import Agent
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.radio import GroundReport, TeamReport, ground_report_bytes
from uav_coop.sim.relay import Relay
from uav_coop.sim.runner import run_mission

BURSTY = GilbertElliottSpec(p_good_to_bad=0.2, p_bad_to_good=0.2, loss_good=0.0, loss_bad=1.0)


def report(sender, seq, step, cell=(3, 4), sensed=(((3, 4), None),)):
    return TeamReport(sender, seq, step, cell, 0, sensed)


def test_ground_section_parses_defaults_to_the_uav_links_and_round_trips():
    doc = scenario_to_dict(load_scenario("lossy"))
    doc["ground"] = {"cell": [25, 25]}
    s = parse_scenario(doc)
    assert s.ground == GroundSpec((24, 24), s.comms)  # 1-based in the file; the UAV links' model
    doc["ground"] = {
        "cell": [1, 50],
        "comms": {"range": 36, "delay": {"min_steps": 1, "max_steps": 1}},
        "repeat": "freshest",
    }
    s = parse_scenario(doc)
    assert s.ground == GroundSpec((0, 49), CommsSpec(range=36.0, delay=DelaySpec(1, 1)), "freshest")
    assert parse_scenario(scenario_to_dict(s)).ground == s.ground
    assert load_scenario("default").ground is None
    assert "ground" not in scenario_to_dict(load_scenario("default"))


@pytest.mark.parametrize(
    ("section", "expected"),
    [
        ({"comms": {}}, "ground.cell: is required"),
        ({"cell": [0, 3]}, "ground.cell: (0, 3) is outside the 50x50 grid"),
        ({"cell": "middle"}, "ground.cell: must be a cell [x, y] of two integers, got str 'middle'"),
        ({"cell": [5, 5], "comms": {"range": -2}}, "ground.comms.range: must be positive, got -2"),
        ({"cell": [5, 5], "comms": {"delay": {"min_steps": 2, "max_steps": 1}}}, "ground.comms.delay.max_steps"),
        ({"cell": [5, 5], "antenna": 3}, "ground.antenna: unknown field (allowed: cell, comms, repeat)"),
        ({"cell": [5, 5], "repeat": "twice"}, "ground.repeat: must be one of freshest, once, got str 'twice'"),
        ([25, 25], "ground: must be a mapping, got list"),
    ],
)
def test_bad_ground_sections_name_the_field(section, expected):
    doc = scenario_to_dict(load_scenario("default"))
    doc["ground"] = section
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc, "mission.yaml")
    assert expected in str(info.value) and "mission.yaml" in str(info.value)


def test_ground_links_are_a_link_class_of_their_own():
    # UAV links reach 2 cells; ground links reach everywhere but lose everything in bursts.
    relay = Relay(CommsSpec(range=2.0), 7, 3, ground=CommsSpec(gilbert_elliott=BURSTY))
    assert relay.ground_id == 3 and list(relay.nodes) == [0, 1, 2, 3]
    positions = {0: (0, 0), 1: (40, 40), 2: (1, 1), 3: (20, 20)}
    for k in range(400):
        relay.offer(0, k, positions, relay.nodes, "uav", seq=k)
        relay.offer(3, k, positions, range(3), "ground", seq=k)
        relay.collect(k)
    far, near = relay.counts[(0, 1)], relay.counts[(0, 2)]
    assert far.dropped[DROP_RANGE] == 400 and near.delivered == 400  # the UAV links' disk
    for link in ((0, 3), (3, 0), (3, 1), (3, 2)):
        counts = relay.counts[link]
        assert counts.dropped[DROP_RANGE] == 0 and 120 < counts.dropped[DROP_LOSS] < 280  # 50 % bursty
    # seeded per directed link: the station's downlinks do not lose the same messages
    lost = {
        r: [rec.seq for rec in relay.records if (rec.sender, rec.receiver) == (3, r) and rec.dropped] for r in (0, 1)
    }
    assert lost[0] != lost[1]
    with pytest.raises(ValueError, match="no radio link 0 -> 4"):
        relay.offer(0, 400, positions, [4], "nowhere")
    assert Relay(CommsSpec(), 0, 3).ground_id is None


def test_station_repeats_each_heard_report_once_and_beacons_when_it_heard_nothing():
    station = GroundStation(3, (10, 10), 3, repeat="once")
    first = station.transmit(1)
    assert first == GroundReport(3, 0, 1, (10, 10), ())
    a, b = report(0, 0, 1), report(2, 0, 1)
    assert station.receive(a) and station.receive(b)
    assert not station.receive(a)  # the same seq again: not repeated twice
    assert station.receive(report(0, 2, 3)) and station.receive(report(0, 1, 2))  # late seq 1: still news
    second = station.transmit(2)
    assert second.seq == 1 and [(r.sender, r.seq) for r in second.relayed] == [(0, 0), (2, 0), (0, 2), (0, 1)]
    assert station.transmit(3).relayed == ()
    heard = station.to_dict()["heard"]
    assert heard["0"] == {"received": 3, "duplicates": 1, "reordered": 1, "gaps": 0, "last_step": 3}
    assert station.to_dict()["repeated"] == 4 and station.to_dict()["cell"] == [11, 11]
    with pytest.raises(ValueError, match="unknown sender 5"):
        station.receive(report(5, 0, 1))
    # its size on the radio grows with what it repeats
    assert ground_report_bytes(second) > ground_report_bytes(first)


def test_freshest_policy_keeps_repeating_each_silent_uavs_latest_report():
    station = GroundStation(3, (10, 10), 3, repeat="freshest")
    old, new, other = report(0, 0, 1), report(0, 1, 2), report(1, 0, 2)
    for r in (new, old, other):  # the late, older report does not replace the fresher one
        station.receive(r)
    assert [(r.sender, r.seq) for r in station.transmit(3).relayed] == [(0, 1), (0, 0), (1, 0)]
    # nothing new: each UAV's freshest report again (the once policy would send none)
    assert [(r.sender, r.seq) for r in station.transmit(4).relayed] == [(0, 1), (1, 0)]
    station.receive(report(1, 1, 4))
    assert [(r.sender, r.seq) for r in station.transmit(5).relayed] == [(1, 1), (0, 1)]
    assert station.repeated == 3 + 2 + 2
    with pytest.raises(ValueError, match="repeat must be one of freshest, once, got 'always'"):
        GroundStation(3, (10, 10), 3, repeat="always")


def test_freshest_station_repeats_more_per_transmission_than_once():
    bursty = CommsSpec(range=36.0, gilbert_elliott=BURSTY)
    base = replace(load_scenario("default"), comms=CommsSpec(range=0.5), seed=4)
    once = run_mission(replace(base, ground=GroundSpec((24, 24), bursty, "once")), "mppp", with_bounds=False)
    fresh = run_mission(replace(base, ground=GroundSpec((24, 24), bursty, "freshest")), "mppp", with_bounds=False)
    # each transmission carries the new reports plus the freshest of every silent UAV
    per_tx = [r.messages["ground"]["repeated"] / r.messages["ground"]["transmissions"] for r in (once, fresh)]
    assert per_tx[1] > per_tx[0] >= 1.0
    assert fresh.all_found and once.all_found


def test_agent_takes_repeats_as_news_once_skips_its_own_and_predicts_the_ground_link():
    pub = load_scenario("default").public
    agent = Agent(pub, 0, "mppp", ground_cell=(24, 24))
    agent.observe(5, (0, 0), 0, None)
    direct = report(1, 0, 4, cell=(7, 7), sensed=(((7, 7), None),))
    assert agent.receive(direct)
    relayed = GroundReport(4, 0, 5, (24, 24), (report(0, 9, 4), direct, report(2, 0, 4, cell=(9, 9))))
    assert agent.receive_ground(relayed) == 1  # own report skipped, the direct copy a duplicate
    assert agent.reception[1].duplicates == 1 and agent.reception[2].received == 1
    assert agent.team[2].cell == (9, 9) and agent.belief.visited[(3, 4)]
    assert agent.receive_ground(relayed) == 0 and agent.ground_reception.duplicates == 1
    ground_view = agent.teammate_views()[-1]
    assert (ground_view.teammate, ground_view.policy, ground_view.last_update_step) == (4, "ground", 5)
    assert ground_view.planned.cell == (24, 24)
    with pytest.raises(ValueError, match="unknown sender 3"):
        agent.receive_ground(replace(relayed, sender=3))
    with pytest.raises(ValueError, match="unknown sender 4"):
        Agent(pub, 0, "mppp").receive_ground(relayed)


def test_a_perfect_station_out_of_direct_range_equals_direct_links_one_step_late():
    """Through the station a report goes up at step k and comes down at k + 1: what the UAVs
    know, and so the mission, equals direct links with a fixed 1-step delay."""
    base = load_scenario("default")
    no_direct = replace(base, comms=CommsSpec(range=0.5), ground=GroundSpec((24, 24), CommsSpec()))
    late = replace(base, comms=CommsSpec(delay=DelaySpec(1, 1)))
    for planner in ("mppp", "ppp"):
        via_ground = run_mission(no_direct, planner, with_bounds=False)
        direct = run_mission(late, planner, with_bounds=False)
        assert via_ground.trajectories == direct.trajectories
        assert via_ground.steps == direct.steps and via_ground.all_found
        assert via_ground.messages["totals"]["dropped_range"] > 0
        station = via_ground.messages["ground"]
        n = len(base.public.vehicles)
        # it heard every report of steps 0..steps-1 and repeated each once, but the last
        # step's: the mission ends before the station's next transmission
        assert all(h["received"] == via_ground.steps and h["gaps"] == 0 for h in station["heard"].values())
        assert station["repeated"] == n * (via_ground.steps - 1)
        assert station["transmissions"] == via_ground.steps - 1  # from step 1 on


def test_a_dead_ground_link_teaches_nothing_and_every_message_is_accounted_for():
    base = load_scenario("default")
    deaf = replace(base, comms=CommsSpec(range=0.5), ground=GroundSpec((24, 24), CommsSpec(loss=1.0)))
    alone = replace(base, comms=CommsSpec(range=0.5))
    a = run_mission(deaf, "mppp", with_bounds=False)
    b = run_mission(alone, "mppp", with_bounds=False)
    assert a.trajectories == b.trajectories  # nothing got through the station
    totals = a.messages["totals"]
    dropped = sum(v for k, v in totals.items() if k.startswith("dropped_"))
    assert totals["sent"] == totals["delivered"] + dropped + totals["in_flight"]
    assert a.messages["ground"]["repeated"] == 0
    ground_rows = [row for row in a.messages["links"] if 4 in (row["sender"], row["receiver"])]
    assert len(ground_rows) == 8 and all(row["delivered"] == 0 for row in ground_rows)
