"""Pure conversions between uav_coop's core types and ROS messages, for the world node.

Cells in messages are the paper's 1-based coordinates; headings are degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from uav_agent.conversions import threat_to_msg  # one Threat conversion for every node
from uav_coop import protocol
from uav_coop.planning.dubins import Pose as DubinsPose
from uav_coop.protocol import QosSpec
from uav_coop.scenario import Scenario
from uav_coop.search.planners import VehicleState
from uav_coop.sim.relay import LinkCounts
from uav_coop.sim.transit import Threat, TransitWorld
from uav_coop.sim.world import Reading, World
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    LinkStats,
    MissionStatus,
    Observation,
    PlanPacket,
    RadioDelivery,
    TeamMessage,
    TransitReport,
)

FRAME_ID = protocol.FRAME_ID


def qos_profile(spec: QosSpec) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE,
    )


def sim_time(step: int, step_period_s: float) -> Time:
    """Simulated time of step ``k`` (:func:`uav_coop.protocol.sim_time`) as a message."""
    sec, nanosec = protocol.sim_time(step, step_period_s)
    return Time(sec=sec, nanosec=nanosec)


def clock_to_msg(step: int, step_period_s: float) -> Clock:
    return Clock(clock=sim_time(step, step_period_s))


def observation_to_msg(
    state: VehicleState, reading: Reading | None, step: int, mission_over: bool, stamp: Time
) -> Observation:
    msg = Observation()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.step = step
    msg.uav_id = state.vehicle_id
    msg.cell_x, msg.cell_y = state.cell[0] + 1, state.cell[1] + 1
    msg.heading_deg = state.heading * 45
    found = None if reading is None else reading.found_peak
    msg.found_target = Observation.NO_TARGET if found is None else found
    msg.mission_over = mission_over
    return msg


def transit_observation_to_msg(
    uav_id: int, step: int, pose: DubinsPose, arrived: bool, threat: Threat | None, stamp: Time
) -> Observation:
    """A transit-phase observation: the continuous pose (1-based cells, radians), with the
    nearest cell and 45° heading for display, and the threat sensor's reading."""
    msg = Observation()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.phase = Observation.PHASE_TRANSIT
    msg.step = step
    msg.uav_id = uav_id
    msg.x, msg.y, msg.heading_rad = pose.x + 1.0, pose.y + 1.0, pose.theta
    msg.cell_x, msg.cell_y = max(round(pose.x), 0) + 1, max(round(pose.y), 0) + 1
    msg.heading_deg = (round(pose.theta / (math.pi / 4)) % 8) * 45
    msg.found_target = Observation.NO_TARGET
    msg.arrived = arrived
    msg.threat = [] if threat is None else [threat_to_msg(threat)]
    return msg


def transit_command_from_msg(msg: Command) -> tuple[int, int, float, int]:
    """``(step, uav_id, turn_rad, plan_revision)`` of a transit command; ``ValueError`` if
    malformed (a turn that is not a finite number)."""
    turn = float(msg.turn_rad)
    if not math.isfinite(turn):
        raise ValueError(f"Command from UAV {msg.uav_id}: turn_rad {turn} is not a finite number")
    return int(msg.step), int(msg.uav_id), turn, int(msg.plan_revision)


def command_from_msg(msg: Command) -> tuple[int, int, int]:
    """``(step, uav_id, wanted_heading)`` (heading in 45° units); ``ValueError`` if malformed."""
    degrees = int(msg.wanted_heading_deg)
    if degrees % 45 != 0:
        raise ValueError(f"Command from UAV {msg.uav_id}: wanted_heading_deg {degrees} is not a multiple of 45")
    return int(msg.step), int(msg.uav_id), (degrees // 45) % 8


def radio_delivery_to_msg(
    step: int,
    receiver: int,
    messages: Sequence[TeamMessage | TransitReport | GroundReport],
    stamp: Time,
    phase: int = Observation.PHASE_SEARCH,
) -> RadioDelivery:
    """What the relay delivered to ``receiver`` during ``step``: the senders' messages as they
    were radioed (not copied field by field), UAV reports and ground-station reports apart,
    each ordered by sent step, then sender (delayed messages from earlier steps first)."""
    msg = RadioDelivery()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.step = step
    msg.receiver = receiver
    msg.phase = phase
    # the station's uplink is processed in the order heard (it replans on the first threat
    # report), so transit reports keep the relay's order
    msg.transit_reports = [m for m in messages if isinstance(m, TransitReport)]
    msg.messages = sorted((m for m in messages if isinstance(m, TeamMessage)), key=lambda m: (m.step, m.sender))
    msg.ground_reports = sorted((m for m in messages if isinstance(m, GroundReport)), key=lambda m: (m.step, m.seq))
    return msg


def plan_shape(report: GroundReport) -> protocol.PlanShape | None:
    """What sizes the plan a station's report carries (``None``: it carries none)."""
    if not report.plan:
        return None
    plan = report.plan[0]
    return protocol.PlanShape(len(plan.uav_ids), len(plan.cells_x), len(plan.threats))


def paths_from_packet(packet: PlanPacket) -> list[list[tuple[int, int]]]:
    """A radioed plan's paths, cells 0-based, in its UAV order (for the record)."""
    out, start = [], 0
    for end in packet.path_ends:
        out.append(
            [
                (int(x) - 1, int(y) - 1)
                for x, y in zip(packet.cells_x[start:end], packet.cells_y[start:end], strict=True)
            ]
        )
        start = end
    return out


def link_stats_to_msg(sender: int, receiver: int, step: int, counts: LinkCounts, stamp: Time) -> LinkStats:
    msg = LinkStats()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.sender, msg.receiver, msg.step = sender, receiver, step
    msg.sent, msg.delivered = counts.sent, counts.delivered
    msg.dropped_range = counts.dropped["range"]
    msg.dropped_loss = counts.dropped["loss"]
    msg.dropped_bandwidth = counts.dropped["bandwidth"]
    msg.dropped_receiver_lost = counts.dropped["receiver_lost"]
    msg.in_flight = counts.in_flight
    return msg


def _status(
    scenario: Scenario, step: int, live: Sequence[int], lost: Sequence[int], late_commands: int, stamp: Time
) -> MissionStatus:
    msg = MissionStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.scenario = scenario.name
    msg.step = step
    msg.k_max = scenario.public.k_max
    msg.state = MissionStatus.STATE_RUNNING
    msg.targets_total = len(scenario.truth.targets)
    msg.max_credits = sum(t.priority for t in scenario.truth.targets)
    msg.live_uavs = sorted(live)
    msg.lost_uavs = sorted(lost)
    msg.late_commands = late_commands
    return msg


def transit_status_to_msg(
    scenario: Scenario, step: int, live: Sequence[int], lost: Sequence[int], late_commands: int, stamp: Time
) -> MissionStatus:
    """Mission status during the transit (ingress) phase: step counts the transit's steps."""
    msg = _status(scenario, step, live, lost, late_commands, stamp)
    msg.phase = Observation.PHASE_TRANSIT
    return msg


def mission_status_to_msg(
    scenario: Scenario, world: World, done: bool, late_commands: int, stamp: Time
) -> MissionStatus:
    msg = _status(
        scenario, world.step, sorted(set(world.states) - world.lost), sorted(world.lost), late_commands, stamp
    )
    msg.phase = Observation.PHASE_SEARCH
    msg.state = MissionStatus.STATE_DONE if done else MissionStatus.STATE_RUNNING
    msg.targets_found = len(world.found_step)
    msg.credits = world.credits
    return msg


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _marker(stamp: Time, ns: str, ident: int, kind: int, x: float, y: float, scale: float, color: ColorRGBA) -> Marker:
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = FRAME_ID
    m.ns, m.id, m.type, m.action = ns, ident, kind, Marker.ADD
    m.pose.position = Point(x=x, y=y, z=0.0)
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = scale
    m.color = color
    m.lifetime = Duration(sec=0, nanosec=0)
    return m


def transit_markers(world: TransitWorld, stamp: Time) -> MarkerArray:
    """Ground truth of the transit for a viewer: each UAV as an arrow along its heading
    (grey once arrived), its ingress point, the known hostile areas (disks of their radius)
    and the pop-up threat once it has appeared (red). Cells 1-based."""
    out = MarkerArray()
    for k, (c, _, r) in enumerate(world.spec.hostile):
        out.markers.append(
            _marker(stamp, "hostile", k, Marker.CYLINDER, c[0] + 1.0, c[1] + 1.0, 2 * r, _color(0.9, 0.4, 0.1, 0.3))
        )
    event = world.spec.popup
    if event is not None and world.popup_active:
        x, y = event.centre[0] + 1.0, event.centre[1] + 1.0
        out.markers.append(
            _marker(stamp, "popup", 0, Marker.CYLINDER, x, y, 2 * event.radius, _color(1.0, 0.0, 0.0, 0.5))
        )
    for k, goal in enumerate(world.goals):
        color = _color(0.1, 0.8, 0.1) if world.arrived[k] else _color(0.2, 0.4, 0.9)
        out.markers.append(_marker(stamp, "ingress_points", k, Marker.CUBE, goal[0] + 1.0, goal[1] + 1.0, 0.8, color))
    for k, pose in enumerate(world.poses):
        color = _color(0.5, 0.5, 0.5) if world.arrived[k] else _color(1.0, 0.6, 0.0)
        m = _marker(stamp, "uavs", k, Marker.ARROW, pose.x + 1.0, pose.y + 1.0, 1.0, color)
        m.pose.orientation.z, m.pose.orientation.w = math.sin(pose.theta / 2), math.cos(pose.theta / 2)
        m.scale.y = m.scale.z = 0.3
        out.markers.append(m)
    return out


def truth_markers(scenario: Scenario, world: World, stamp: Time) -> MarkerArray:
    """Ground truth for a viewer: targets (green once found), prior peak centres, vehicles."""
    out = MarkerArray()

    def marker(ns: str, ident: int, kind: int, x: float, y: float, scale: float, color: ColorRGBA) -> Marker:
        return _marker(stamp, ns, ident, kind, x, y, scale, color)

    for t in scenario.truth.targets:
        found = t.peak in world.found_step
        color = _color(0.1, 0.8, 0.1) if found else _color(0.9, 0.1, 0.1)
        out.markers.append(marker("targets", t.peak, Marker.SPHERE, t.cell[0] + 1.0, t.cell[1] + 1.0, 1.2, color))
    for i, p in enumerate(scenario.public.peaks):
        out.markers.append(
            marker(
                "prior_peaks",
                i,
                Marker.CYLINDER,
                p.centre[0] + 1.0,
                p.centre[1] + 1.0,
                2 * p.width,
                _color(0.2, 0.4, 0.9, 0.25),
            )
        )
    for vid, state in world.states.items():
        color = _color(0.5, 0.5, 0.5) if vid in world.lost else _color(1.0, 0.6, 0.0)
        out.markers.append(marker("uavs", vid, Marker.CUBE, state.cell[0] + 1.0, state.cell[1] + 1.0, 0.9, color))
    return out
