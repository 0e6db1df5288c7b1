"""Conversions between core types and messages, built in memory."""

from dataclasses import replace

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ground_planner import conversions as ground_conv
from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.protocol import QosSpec
from uav_coop.scenario import load_scenario
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import VehicleState, plan_toward
from uav_coop.sim.mission import Mission, SearchObservation, TransitObservation
from uav_coop.sim.radio import GroundReport, TeamReport
from uav_coop.sim.relay import LinkCounts
from uav_coop_msgs.msg import Command, MissionStatus, Observation, RadioDelivery, TeamMessage
from uav_coop_msgs.msg import GroundReport as GroundReportMsg
from uav_coop_ros.node_tools import qos_profile, sim_time
from world_sim import conversions as world_conv

#: The default scenario's: a 50x50 grid, 4 UAVs (the station is 4), 3 targets.
BOUNDS = agent_conv.Bounds.of(load_scenario("default"))


def test_team_report_round_trips():
    report = TeamReport(
        sender=2,
        seq=7,
        step=11,
        cell=(0, 49),
        heading=7,
        sensed=(((3, 4), None), ((5, 6), 1)),
        goal=(10, 12),
        plan=((1, 48), (2, 47)),
    )
    msg = agent_conv.report_to_msg(report, sim_time(11, 1.0))
    assert (msg.cell_x, msg.cell_y, msg.heading_deg) == (1, 50, 315)  # paper coordinates, degrees
    assert list(msg.sensed_target) == [Observation.NO_TARGET, 1]
    assert agent_conv.report_from_msg(msg, BOUNDS) == report
    empty = TeamReport(sender=0, seq=0, step=0, cell=(0, 0), heading=1, sensed=((((0, 0)), None),))
    assert agent_conv.report_from_msg(agent_conv.report_to_msg(empty, sim_time(0, 1.0)), BOUNDS) == empty


def test_malformed_team_message_names_the_field():
    msg = TeamMessage(sender=3, cell_x=1, cell_y=1, heading_deg=0)
    msg.sensed_x, msg.sensed_y, msg.sensed_target = [1, 2], [1], [-1, -1]
    with pytest.raises(ValueError, match="sensed_x, sensed_y and sensed_target differ in length"):
        agent_conv.report_from_msg(msg, BOUNDS)
    msg = TeamMessage(sender=3, cell_x=0, cell_y=4, heading_deg=0)
    with pytest.raises(ValueError, match=r"TeamMessage.cell: \(0, 4\) is not a cell of the 50x50 grid"):
        agent_conv.report_from_msg(msg, BOUNDS)
    msg = TeamMessage(sender=3, cell_x=2, cell_y=4, heading_deg=30)
    with pytest.raises(ValueError, match="heading_deg: 30 is not a multiple of 45"):
        agent_conv.report_from_msg(msg, BOUNDS)
    msg = TeamMessage(sender=3, cell_x=2, cell_y=4, heading_deg=0, plan_x=[3, 4, 5], plan_y=[3, 0, 1])
    with pytest.raises(ValueError, match=r"UAV 3: plan\[1\]: \(4, 0\) is not a cell of the 50x50 grid"):
        agent_conv.report_from_msg(msg, BOUNDS)
    msg = TeamMessage(sender=3, cell_x=2, cell_y=4, heading_deg=0, plan_x=[3, 4], plan_y=[3])
    with pytest.raises(ValueError, match="UAV 3: plan: x and y differ in length"):
        agent_conv.report_from_msg(msg, BOUNDS)


def test_observation_and_command_round_trip_between_world_and_agent():
    state = VehicleState(1, (49, 0), 3)
    msg = world_conv.observation_to_msg(SearchObservation(1, 4, (49, 0), 3, 2), sim_time(4, 0.5))
    obs = agent_conv.observation_from_msg(msg, BOUNDS)
    assert (obs.step, obs.uav, obs.cell, obs.heading, obs.found_peak, obs.over) == (
        4,
        1,
        (49, 0),
        3,
        2,
        False,
    )
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 0)
    plan = plan_toward(state, (40, 10), 50, 50, "C2")
    cmd = agent_conv.command_to_msg(plan, 4, sim_time(4, 1.0))
    assert world_conv.command_from_msg(cmd) == (4, 1, plan.wanted_heading, 0, "search")
    with pytest.raises(ValueError, match="not a multiple of 45"):
        world_conv.command_from_msg(Command(step=1, uav_id=0, wanted_heading_deg=10))


def test_belief_grid_is_row_major_with_x_fastest():
    s = load_scenario("default")
    belief = SearchBelief(s.public.peaks, 50, 50)
    grid = agent_conv.belief_to_msg(belief, sim_time(0, 1.0))
    data = np.array(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
    assert data.max() == 100 and data[39, 39] == 100  # the (40, 40) peak, row y then column x
    assert data[45, 5] > data[5, 45]  # (6, 46) holds a peak, (46, 6) does not
    assert (grid.info.origin.position.x, grid.info.resolution) == (0.5, 1.0)


def test_plan_path_starts_at_the_vehicle_and_ends_at_the_goal():
    plan = plan_toward(VehicleState(0, (0, 0), 1), (6, 3), 50, 50, "DS")
    path = agent_conv.plan_to_msg(plan, sim_time(3, 1.0))
    xy = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
    assert xy[0] == (1.0, 1.0) and xy[-1] == (7.0, 4.0)
    assert len(xy) == len(plan.trajectory) + 1


def test_status_links_and_markers():
    s = load_scenario("default")
    mission = Mission(s)
    mission.mark_lost(2)
    mission.begin_step()
    for _ in range(3):
        assert mission.command(0, 0, 1) == "not this step"  # before the radio: refused, counted
    status = world_conv.mission_status_to_msg(mission, sim_time(0, 1.0))
    assert (list(status.live_uavs), list(status.lost_uavs), status.late_commands) == ([0, 1, 3], [2], 3)
    assert status.state == MissionStatus.STATE_RUNNING and status.phase == Observation.PHASE_SEARCH
    world = mission.world
    counts = LinkCounts(sent=5, delivered=3)
    counts.dropped["range"] = 2
    link = world_conv.link_stats_to_msg(0, 1, 9, counts, sim_time(9, 1.0))
    assert (link.sent, link.delivered, link.dropped_range, link.dropped_loss) == (5, 3, 2, 0)
    markers = world_conv.truth_markers(s, world, sim_time(0, 1.0))
    assert {m.ns for m in markers.markers} == {"targets", "prior_peaks", "uavs"}


def test_qos_profiles_follow_the_protocol():
    from rclpy.qos import DurabilityPolicy, LivelinessPolicy, ReliabilityPolicy

    lockstep = qos_profile(protocol.LOCKSTEP)
    assert lockstep.reliability == ReliabilityPolicy.RELIABLE
    assert protocol.PHASE_JOIN == Observation.PHASE_JOIN  # the core's bag comparison knows it by number
    assert lockstep.depth == protocol.LOCKSTEP.depth >= 64  # headroom against a flood (bench_flood.py)
    assert lockstep.durability == DurabilityPolicy.VOLATILE  # a late joiner sees the current step
    latched = qos_profile(protocol.LATCHED)
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL and latched.depth == 1
    assert qos_profile(protocol.CLOCK).reliability == ReliabilityPolicy.BEST_EFFORT
    assert latched.liveliness == LivelinessPolicy.SYSTEM_DEFAULT
    heartbeat = qos_profile(protocol.WORLD_ALIVE)  # no lease: the world's signed heartbeats tell
    assert heartbeat.durability == DurabilityPolicy.VOLATILE and heartbeat.liveliness == LivelinessPolicy.SYSTEM_DEFAULT
    leased = qos_profile(QosSpec(reliable=True, transient_local=False, depth=1, liveliness_lease_s=3.0))
    assert leased.liveliness == LivelinessPolicy.AUTOMATIC  # a foreign bag's lease, replayed
    assert leased.liveliness_lease_duration.nanoseconds == 3_000_000_000


def test_radio_delivery_keeps_the_radioed_messages_in_sender_order():
    radios = [
        agent_conv.report_to_msg(
            TeamReport(sender=s, seq=s + 10, step=4, cell=(s, 2 * s), heading=s, sensed=(((s, 1), None),)),
            sim_time(4, 1.0),
        )
        for s in (3, 0, 2)
    ]
    msg = world_conv.radio_delivery_to_msg(4, 1, radios, sim_time(4, 1.0))
    assert (msg.step, msg.receiver) == (4, 1)
    assert [m.sender for m in msg.messages] == [0, 2, 3]
    back = deserialize_message(serialize_message(msg), RadioDelivery)
    assert [agent_conv.report_from_msg(m, BOUNDS) for m in back.messages] == [
        agent_conv.report_from_msg(r, BOUNDS) for r in sorted(radios, key=lambda m: m.sender)
    ]
    assert world_conv.radio_delivery_to_msg(5, 2, [], sim_time(5, 1.0)).messages == []


def test_teammate_estimates_and_markers_show_the_agents_view():
    from dataclasses import replace as dc_replace

    from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
    from uav_coop.estimation.teammates import TeammateModel
    from uav_coop.sim.agent import Agent

    pub = load_scenario("default").public
    agent = Agent(pub, 0, "mppp", {}, TeammateModel("olfo", order=1))
    agent.observe(0, pub.vehicles[0].start, pub.vehicles[0].heading, None)
    plan = ((47, 3), (46, 4))
    agent.receive(TeamReport(sender=1, seq=0, step=0, cell=(48, 2), heading=3, sensed=(((48, 2), None),), plan=plan))
    agent.observe(2, (2, 2), 1, None)  # two steps later, nothing new from anyone
    views = agent.teammate_views()
    assert [v.teammate for v in views] == [1, 2, 3]
    msg = agent_conv.teammate_estimate_to_msg(views[0], 0, sim_time(2, 1.0))
    assert (msg.observer, msg.teammate, msg.policy, msg.last_update_step, msg.last_report_step) == (0, 1, "olfo", 0, 0)
    assert (msg.cell_x, msg.cell_y) == (47, 5)  # OLFO: the second cell of its plan, 1-based
    assert msg.received == 1 and sum(msg.state_probabilities) == pytest.approx(1.0)
    never = agent_conv.teammate_estimate_to_msg(views[1], 0, sim_time(2, 1.0))
    assert (never.last_update_step, never.received) == (-1, 0)
    markers = agent_conv.teammate_markers(views, 0, 2, sim_time(2, 1.0)).markers
    assert len(markers) == 6 and markers[0].ns == "uav0/teammates"
    assert (markers[0].pose.position.x, markers[0].pose.position.y) == (47.0, 5.0)
    assert markers[1].text.startswith("uav1: 2 steps old")
    assert "never heard" in markers[3].text
    naive = Agent(pub, 0, "mppp", {}, dc_replace(TeammateModel(), policy="naive"))
    naive.observe(0, pub.vehicles[0].start, pub.vehicles[0].heading, None)
    naive.receive(TeamReport(sender=1, seq=0, step=0, cell=(48, 2), heading=3, sensed=(), plan=plan))
    naive.observe(2, (2, 2), 1, None)
    assert naive.teammate_views()[0].planned.cell == (48, 2)  # naive: the last report as is
    assert CommsSpec(gilbert_elliott=GilbertElliottSpec(0.1, 0.1)).max_delay == 0


def _team_msg(sender, seq, step, n_sensed, n_plan):
    sensed = tuple(((sender + k, k), None if k % 3 else 1) for k in range(n_sensed))
    plan = tuple((k, sender) for k in range(n_plan))
    report = TeamReport(sender, seq, step, (sender, 0), 2, sensed, (9, 9) if n_plan else None, plan)
    return agent_conv.report_to_msg(report, sim_time(step, 1.0))


@pytest.mark.parametrize("shape", [(0, 0), (1, 0), (1, 7), (3, 2), (12, 40)])
def test_message_size_formulas_equal_what_rclpy_serializes(shape):
    """The bandwidth and path-loss models charge these sizes in both the core and the ROS relay."""
    n_sensed, n_plan = shape
    msg = _team_msg(1, 0, 3, n_sensed, n_plan)
    assert len(serialize_message(msg)) == protocol.team_message_size(n_sensed, n_plan)
    relayed = [_team_msg(s, s, 3, n_sensed + s, max(n_plan - s, 0)) for s in range(3)]
    for repeats in (relayed[:0], relayed[:1], relayed):
        ground = ground_conv.ground_report_to_msg(GroundReport(3, 5, 4, (24, 24), tuple(repeats)), sim_time(4, 1.0))
        shapes = [(len(m.sensed_x), len(m.plan_x)) for m in repeats]
        assert len(serialize_message(ground)) == protocol.ground_report_size(shapes)
        # the world's relay charges what its headers say: the same bytes
        assert world_conv.ground_header_from_msg(ground, 50, 50).size_bytes == len(serialize_message(ground))
    assert world_conv.report_header_from_msg(msg, 50, 50).size_bytes == len(serialize_message(msg))


def test_the_world_refuses_a_report_whose_cells_are_off_the_grid():
    msg = _team_msg(1, 0, 3, 2, 0)
    msg.sensed_x[1] = 51
    with pytest.raises(ValueError, match=r"sensed: cell \(51, .*\) is off the 50x50 grid"):
        world_conv.report_header_from_msg(msg, 50, 50)
    msg.sensed_x = [1]
    with pytest.raises(ValueError, match="1 x but 2 y"):
        world_conv.report_header_from_msg(msg, 50, 50)


def test_ground_report_round_trips_into_the_agents_core_report_and_names_bad_repeats():
    THREE = replace(BOUNDS, n_uavs=3)  # the station is UAV 3 here
    repeats = (_team_msg(0, 4, 6, 2, 3), _team_msg(2, 1, 5, 1, 0))
    msg = ground_conv.ground_report_to_msg(GroundReport(3, 8, 7, (24, 0), repeats), sim_time(7, 1.0))
    assert (msg.sender, msg.seq, msg.step, msg.cell_x, msg.cell_y) == (3, 8, 7, 25, 1)
    back = agent_conv.ground_report_from_msg(deserialize_message(serialize_message(msg), GroundReportMsg), THREE)
    assert back == GroundReport(3, 8, 7, (24, 0), tuple(agent_conv.report_from_msg(m, THREE) for m in repeats))
    msg.relayed[1].plan_x = [0]
    msg.relayed[1].plan_y = [4]
    with pytest.raises(ValueError, match=r"GroundReport 8: relayed\[1\]: .*plan\[0\]: \(0, 4\) is not a cell of"):
        agent_conv.ground_report_from_msg(msg, THREE)
    msg.cell_x = 0
    msg.relayed = []
    with pytest.raises(ValueError, match=r"GroundReport.cell: \(0, 1\)"):
        agent_conv.ground_report_from_msg(msg, THREE)


def test_radio_delivery_carries_ground_reports_apart_and_the_uplink_is_checked():
    team = [_team_msg(s, 0, 4, 1, 0) for s in (2, 0)]
    late = ground_conv.ground_report_to_msg(GroundReport(4, 2, 3, (1, 1)), sim_time(3, 1.0))
    now = ground_conv.ground_report_to_msg(GroundReport(4, 3, 4, (1, 1)), sim_time(4, 1.0))
    msg = world_conv.radio_delivery_to_msg(4, 1, [now, *team, late], sim_time(4, 1.0))
    assert [m.sender for m in msg.messages] == [0, 2]
    assert [g.seq for g in msg.ground_reports] == [2, 3]
    up = world_conv.radio_delivery_to_msg(4, 4, team, sim_time(4, 1.0))
    good, refused = ground_conv.uplink_from_msg(up, 4, BOUNDS)
    assert [m.sender for m in good] == [0, 2] and refused == []
    with pytest.raises(ValueError, match=r"RadioDelivery.receiver: 1 is not the ground station \(4\)"):
        ground_conv.uplink_from_msg(msg, 4, BOUNDS)
    up.messages[1].sender = 7  # one bad report is refused, the others repeated
    good, refused = ground_conv.uplink_from_msg(up, 4, BOUNDS)
    assert [m.sender for m in good] == [0]
    assert refused == ["messages[1]: TeamMessage.sender: 7 is not a UAV (0..3)"]


def test_the_ground_link_is_published_with_the_teammates_and_drawn_as_the_station():
    from uav_coop.sim.agent import Agent

    pub = load_scenario("default").public
    agent = Agent(pub, 1, "mppp", ground_cell=(24, 24))
    agent.observe(3, pub.vehicles[1].start, pub.vehicles[1].heading, None)
    agent.receive_ground(GroundReport(4, 0, 3, (24, 24), (_team_report(2, 0, 2),)))
    agent.observe(5, pub.vehicles[1].start, pub.vehicles[1].heading, None)
    views = agent.teammate_views()
    assert [v.teammate for v in views] == [0, 2, 3, 4]
    msg = agent_conv.teammate_estimate_to_msg(views[-1], 1, sim_time(5, 1.0))
    assert (msg.teammate, msg.policy, msg.last_update_step, msg.last_report_step) == (4, "ground", 3, 3)
    assert (msg.cell_x, msg.cell_y, msg.received) == (25, 25, 1)
    markers = agent_conv.teammate_markers(views, 1, 5, sim_time(5, 1.0)).markers
    station, label = markers[-2:]
    assert station.type == station.CUBE and (station.pose.position.x, station.pose.position.y) == (25.0, 25.0)
    assert label.text.startswith("ground: 2 steps old")
    assert markers[0].type == markers[0].ARROW and markers[1].text.startswith("uav0:")


def _team_report(sender, seq, step):
    return TeamReport(sender, seq, step, (sender, 0), 2, (((sender, 1), None),))


def test_reference_plan_carries_the_pareto_solution_and_paths_face_their_next_cell():
    import math

    import numpy as np

    from uav_coop.planning.pareto import TransitProblem, pareto_paths
    from uav_coop_msgs.msg import ReferencePlan

    problem = TransitProblem(np.zeros((10, 8)), ((0, 0), (0, 7)), ((9, 7), (9, 0)))
    solution = pareto_paths(problem, (0.3, 0.7))
    msg = ground_conv.reference_plan_to_msg(solution, 2, sim_time(5, 1.0))
    back = deserialize_message(serialize_message(msg), ReferencePlan)
    assert back.revision == 2 and list(back.lambdas) == pytest.approx([0.3, 0.7])
    assert list(back.objectives) == pytest.approx(solution.objectives)
    assert list(back.survival) == pytest.approx([1.0, 1.0]) and back.potential == pytest.approx(solution.potential)
    for path_msg, cells in zip(back.paths, solution.paths, strict=True):
        xy = [(p.pose.position.x, p.pose.position.y) for p in path_msg.poses]
        assert xy == [(x + 1.0, y + 1.0) for x, y in cells]  # 1-based cell centres
        first, second = cells[0], cells[1]
        yaw = 2 * math.atan2(path_msg.poses[0].pose.orientation.z, path_msg.poses[0].pose.orientation.w)
        assert yaw == pytest.approx(math.atan2(second[1] - first[1], second[0] - first[0]))
        assert path_msg.header.frame_id == protocol.FRAME_ID


def _station_update():
    from uav_coop.planning.dubins import Pose
    from uav_coop.planning.pareto import ParetoConfig
    from uav_coop.sim.radio import TransitReport
    from uav_coop.sim.transit.planning import popup_threat
    from uav_coop.sim.transit.station import TransitStation

    scenario = load_scenario("ingress")
    threat = popup_threat(scenario.transit)
    station = TransitStation(scenario, ParetoConfig())
    station.receive(TransitReport(3, 9, Pose(29.0, 7.0, 0.0), True, None), 9)  # arrived: not in the plan
    return scenario, threat, station.receive(TransitReport(1, 9, Pose(10.0, 21.0, 0.5), False, threat), 9)


def test_transit_messages_are_the_sizes_the_relay_charges():
    from uav_coop.planning.dubins import Pose
    from uav_coop.sim.radio import TransitReport, plan_update_size, transit_report_size

    _, threat, update = _station_update()
    for with_threat in (None, threat):
        report = TransitReport(2, 7, Pose(3.25, 4.5, -1.0), False, with_threat)
        msg = agent_conv.transit_report_to_msg(report, sim_time(7, 1.0))
        assert len(serialize_message(msg)) == transit_report_size(report)
    plan = ground_conv.plan_update_to_packet(update, 12.5)
    for carried in (None, plan):
        ground = ground_conv.transit_ground_report_to_msg(4, 10, 10, (0, 24), carried, sim_time(10, 1.0))
        assert ground.phase == Observation.PHASE_TRANSIT
        assert len(serialize_message(ground)) == plan_update_size(None if carried is None else update)
        header = world_conv.ground_header_from_msg(ground, 50, 50)
        assert header.size_bytes == len(serialize_message(ground))  # what the world's relay charges
        assert (header.plan is None) == (carried is None)
        if header.plan is not None:
            assert header.plan.shape == protocol.PlanShape(3, sum(len(p) for p in update.paths.values()), 1)


def test_transit_report_and_plan_round_trip_into_the_core_and_name_bad_fields():
    import math

    from uav_coop.planning.dubins import Pose
    from uav_coop.sim.radio import TransitReport
    from uav_coop_msgs.msg import PlanPacket, ReferencePlan
    from uav_coop_msgs.msg import TransitReport as TransitReportMsg

    _, threat, update = _station_update()
    report = TransitReport(2, 7, Pose(3.25, 4.5, -1.0), True, threat)
    msg = deserialize_message(
        serialize_message(agent_conv.transit_report_to_msg(report, sim_time(7, 1.0))), TransitReportMsg
    )
    assert (msg.x, msg.y, msg.seq) == (4.25, 5.5, 7)  # 1-based on the wire
    assert agent_conv.transit_report_from_msg(msg, BOUNDS) == report
    with pytest.raises(ValueError, match=r"TransitReport.sender: 2 is not a UAV \(0..1\)"):
        agent_conv.transit_report_from_msg(msg, replace(BOUNDS, n_uavs=2))
    msg.x = math.nan
    with pytest.raises(ValueError, match=r"TransitReport\.x: nan is not a finite number"):
        agent_conv.transit_report_from_msg(msg, BOUNDS)
    plan = deserialize_message(
        serialize_message(ground_conv.plan_update_to_msg(update, sim_time(9, 1.0), 12.5)), ReferencePlan
    )
    assert list(plan.uav_ids) == [0, 1, 2] and plan.planned_step == 9 and plan.planning_ms == 12.5
    back = agent_conv.plan_update_from_msg(plan, BOUNDS)
    assert (back.revision, back.paths, back.threats, back.planned_step) == (1, update.paths, (threat,), 9)
    packet = deserialize_message(serialize_message(ground_conv.plan_update_to_packet(update, 12.5)), PlanPacket)
    assert list(packet.cells_x[: packet.path_ends[0]]) == [x + 1 for x, _ in update.paths[0]]
    assert agent_conv.plan_update_from_packet(packet, BOUNDS).paths == update.paths
    assert world_conv.paths_from_packet(packet) == [list(update.paths[k]) for k in sorted(update.paths)]
    packet.path_ends = [packet.path_ends[0], packet.path_ends[0], packet.path_ends[2]]
    with pytest.raises(ValueError, match=r"PlanPacket.path_ends\[1\]: .* does not end a non-empty path"):
        agent_conv.plan_update_from_packet(packet, BOUNDS)
    plan.uav_ids = [0, 1, 7]
    with pytest.raises(ValueError, match=r"ReferencePlan.uav_ids\[2\]: 7 is not a UAV"):
        agent_conv.plan_update_from_msg(plan, BOUNDS)
    plan.uav_ids = [0, 1]
    with pytest.raises(ValueError, match="2 uav_ids for 3 paths"):
        agent_conv.plan_update_from_msg(plan, BOUNDS)


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("intensity", 1e308, r"threat\[0\]\.intensity: must be at least 0 and at most 100"),
        ("intensity", -0.5, r"threat\[0\]\.intensity: must be at least 0"),
        ("radius", 1e-320, r"threat\[0\]\.radius: must be from 0\.1 to 8000 cells"),
        ("radius", 1e300, r"threat\[0\]\.radius: must be from 0\.1"),
        ("centre_x", 1e300, r"threat\[0\]\.centre: \(1e\+300, .*\) is off the"),
    ],
)
def test_a_threat_out_of_any_scenario_s_ranges_is_refused_naming_its_field(field, value, expected):
    # Each of these, planned around, overflowed the station's risk sums (it crashed).
    from uav_coop.planning.dubins import Pose
    from uav_coop.sim.radio import Threat, TransitReport

    report = TransitReport(1, 3, Pose(3.0, 4.0, 0.0), False, Threat((10.0, 10.0), 0.5, 3.0))
    msg = agent_conv.transit_report_to_msg(report, sim_time(3, 1.0))
    assert agent_conv.transit_report_from_msg(msg, BOUNDS) == report
    setattr(msg.threat[0], field, value)
    with pytest.raises(ValueError, match=expected):
        agent_conv.transit_report_from_msg(msg, BOUNDS)


def test_transit_observation_and_command_round_trip_between_world_and_agent():
    import math

    from uav_coop.planning.dubins import Pose

    _, threat, _ = _station_update()
    pose = Pose(10.4, 20.6, 3 * math.pi / 4 + 0.1)
    msg = world_conv.observation_to_msg(TransitObservation(1, 12, pose, False, threat), sim_time(12, 1.0))
    assert (msg.phase, msg.cell_x, msg.cell_y, msg.heading_deg) == (Observation.PHASE_TRANSIT, 11, 22, 135)
    obs = agent_conv.transit_observation_from_msg(deserialize_message(serialize_message(msg), Observation), BOUNDS)
    assert obs.pose.x == pytest.approx(pose.x) and obs.pose.theta == pose.theta and obs.threat == threat
    cmd = agent_conv.transit_command_to_msg(1, 12, -0.25, 1, sim_time(12, 1.0))
    assert world_conv.command_from_msg(cmd) == (12, 1, -0.25, 1, "transit")
    msg.threat[0].radius = 0.0
    with pytest.raises(ValueError, match=r"Observation.threat\[0\].radius: must be from 0.1 to 8000 cells, got 0"):
        agent_conv.transit_observation_from_msg(msg, BOUNDS)


def test_transit_markers_show_uavs_along_their_heading_and_the_popup_once_it_appeared():
    import math

    from uav_coop.sim.transit.planning import transit_foraging
    from uav_coop.sim.transit.world import TransitWorld

    scenario = load_scenario("ingress")
    world = TransitWorld(scenario, transit_foraging(scenario.transit))
    before = world_conv.transit_markers(world, sim_time(1, 1.0))
    assert "popup" not in {m.ns for m in before.markers}
    world.step = scenario.transit.popup.step
    world.arrived[2] = True
    after = {(m.ns, m.id): m for m in world_conv.transit_markers(world, sim_time(12, 1.0)).markers}
    assert after[("popup", 0)].pose.position.x == scenario.transit.popup.centre[0] + 1.0
    assert len([k for k in after if k[0] == "hostile"]) == len(scenario.transit.hostile)
    arrow = after[("uavs", 1)]
    assert (arrow.pose.position.x, arrow.pose.position.y) == (1.0, 20.0)
    assert 2 * math.atan2(arrow.pose.orientation.z, arrow.pose.orientation.w) == world.poses[1].theta
    assert after[("uavs", 2)].color.r == after[("uavs", 2)].color.g  # arrived: grey


def test_the_flown_curve_is_published_one_based_facing_ahead():
    import math

    from uav_coop.planning.dubins import Pose
    from uav_coop.planning.smoothing import SmoothingConfig, smooth_path

    curve = smooth_path([(0, 0), (5, 0), (5, 5)], Pose(0.0, 0.0, 0.0), SmoothingConfig(radius=1.0))
    points = np.array([(p.x, p.y) for p in curve])
    msg = agent_conv.curve_to_msg(points, sim_time(3, 1.0))
    assert len(msg.poses) == len(curve) and msg.header.frame_id == protocol.FRAME_ID
    assert (msg.poses[0].pose.position.x, msg.poses[0].pose.position.y) == (1.0, 1.0)
    for pose, p in zip(msg.poses[:-1], curve[:-1], strict=True):
        yaw = 2 * math.atan2(pose.pose.orientation.z, pose.pose.orientation.w)
        assert math.cos(yaw - p.theta) > 0.9  # faces along the curve


def test_uav_id_lists_expand_in_order_and_refuse_what_is_not_one():
    """agents_node --uav-ids (start_uavs.sh IDS): ranges and lists, each id once."""
    from uav_agent.parameters import parse_uav_ids

    assert parse_uav_ids("0-3,8,2") == [0, 1, 2, 3, 8]
    assert parse_uav_ids("5") == [5]
    for bad, message in [
        ("0-x", "must look like"),
        ("3-1", "runs backwards"),
        ("", "must look like"),
        ("0-999999", "not a UAV index"),
    ]:
        with pytest.raises(ValueError, match=message):
            parse_uav_ids(bad)
