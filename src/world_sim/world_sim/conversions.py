"""Pure conversions between uav_coop's core types and ROS messages, for the world node.

Cells in messages are the paper's 1-based coordinates; headings are degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from uav_agent.conversions import cell_pose, threat_to_msg  # one conversion each for every node
from uav_coop import protocol
from uav_coop.model import Scenario
from uav_coop.search.kinematics import Cell
from uav_coop.sim.mission import SEARCH, TRANSIT, Mission, SearchObservation, TransitObservation
from uav_coop.sim.radio import GroundHeader, PlanRecord, ReportHeader, TransitHeader
from uav_coop.sim.relay import LinkCounts
from uav_coop.sim.transit.world import TransitWorld
from uav_coop.sim.world import World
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
from uav_coop_ros.node_tools import sim_time

FRAME_ID = protocol.FRAME_ID


def clock_to_msg(step: int, step_period_s: float) -> Clock:
    return Clock(clock=sim_time(step, step_period_s))


def search_observation_to_msg(obs: SearchObservation, stamp: Time) -> Observation:
    msg = Observation()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.phase = Observation.PHASE_SEARCH
    msg.step = obs.step
    msg.uav_id = obs.uav
    msg.cell_x, msg.cell_y = obs.cell[0] + 1, obs.cell[1] + 1
    msg.heading_deg = obs.heading * 45
    msg.found_target = Observation.NO_TARGET if obs.found_peak is None else obs.found_peak
    msg.mission_over = obs.over
    return msg


def transit_observation_to_msg(obs: TransitObservation, stamp: Time) -> Observation:
    """A transit-phase observation: the continuous pose (1-based cells, radians), with the
    nearest cell and 45° heading for display, and the threat sensor's reading."""
    msg = Observation()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.phase = Observation.PHASE_TRANSIT
    msg.step = obs.step
    msg.uav_id = obs.uav
    pose = obs.pose
    msg.x, msg.y, msg.heading_rad = pose.x + 1.0, pose.y + 1.0, pose.theta
    msg.cell_x, msg.cell_y = max(round(pose.x), 0) + 1, max(round(pose.y), 0) + 1
    msg.heading_deg = (round(pose.theta / (math.pi / 4)) % 8) * 45
    msg.found_target = Observation.NO_TARGET
    msg.arrived = obs.arrived
    msg.threat = [] if obs.threat is None else [threat_to_msg(obs.threat)]
    msg.mission_over = obs.over
    return msg


def observation_to_msg(obs: SearchObservation | TransitObservation, stamp: Time) -> Observation:
    if isinstance(obs, TransitObservation):
        return transit_observation_to_msg(obs, stamp)
    return search_observation_to_msg(obs, stamp)


def _cells(xs: Sequence[int], ys: Sequence[int], width: int, height: int, what: str) -> tuple[Cell, ...]:
    if len(xs) != len(ys):
        raise ValueError(f"{what}: {len(xs)} x but {len(ys)} y")
    if xs and (min(xs) < 1 or max(xs) > width or min(ys) < 1 or max(ys) > height):
        x, y = next((x, y) for x, y in zip(xs, ys, strict=True) if not (1 <= x <= width and 1 <= y <= height))
        raise ValueError(f"{what}: cell ({x}, {y}) is off the {width}x{height} grid")
    return tuple((int(x) - 1, int(y) - 1) for x, y in zip(xs, ys, strict=True))


def report_header_from_msg(msg: TeamMessage, width: int, height: int) -> ReportHeader:
    """What the engine reads of a UAV's TeamMessage; ``ValueError`` for cells off the grid."""
    sensed = _cells(msg.sensed_x, msg.sensed_y, width, height, f"TeamMessage from UAV {msg.sender}: sensed")
    if len(msg.plan_x) != len(msg.plan_y):
        raise ValueError(f"TeamMessage from UAV {msg.sender}: plan has {len(msg.plan_x)} x but {len(msg.plan_y)} y")
    return ReportHeader(int(msg.sender), int(msg.seq), int(msg.step), sensed, len(msg.plan_x))


def transit_header_from_msg(msg: TransitReport, width: int, height: int) -> TransitHeader:
    """What the engine reads of a UAV's TransitReport; ``ValueError`` for a pose that is not
    finite or off the grid, or a malformed threat."""
    values = (msg.x, msg.y, msg.heading_rad)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"TransitReport from UAV {msg.sender}: pose {values} is not finite")
    if not (0.0 <= msg.x <= width + 1.0 and 0.0 <= msg.y <= height + 1.0):
        raise ValueError(
            f"TransitReport from UAV {msg.sender}: ({msg.x:g}, {msg.y:g}) is off the {width}x{height} grid"
        )
    if len(msg.threat) > 1:
        raise ValueError(f"TransitReport from UAV {msg.sender}: {len(msg.threat)} threats (at most 1)")
    for t in msg.threat:
        if not all(math.isfinite(v) for v in (t.centre_x, t.centre_y, t.intensity, t.radius)) or t.radius <= 0:
            raise ValueError(f"TransitReport from UAV {msg.sender}: a malformed threat")
    return TransitHeader(int(msg.sender), int(msg.step), len(msg.threat) > 0)


def plan_record_from_packet(packet: PlanPacket) -> PlanRecord:
    """What the record keeps of a station's radioed plan; ``ValueError`` if malformed."""
    ends = [int(e) for e in packet.path_ends]
    if len(ends) != len(packet.uav_ids) or ends != sorted(ends) or (ends and ends[-1] != len(packet.cells_x)):
        raise ValueError("PlanPacket: path_ends do not match uav_ids and the cells")
    if len(packet.cells_x) != len(packet.cells_y):
        raise ValueError("PlanPacket: cells_x and cells_y differ in length")
    return PlanRecord(
        int(packet.revision),
        int(packet.planned_step),
        float(packet.planning_ms),
        tuple(int(u) for u in packet.uav_ids),
        tuple(tuple(p) for p in paths_from_packet(packet)),
        len(packet.threats),
    )


def ground_header_from_msg(msg: GroundReport, width: int, height: int) -> GroundHeader:
    """What the engine reads of the station's GroundReport; ``ValueError`` if malformed."""
    relayed = tuple(report_header_from_msg(m, width, height) for m in msg.relayed)
    plan = plan_record_from_packet(msg.plan[0]) if msg.plan else None
    return GroundHeader(int(msg.seq), int(msg.step), relayed, plan)


def radio_delivery_to_msg(
    step: int,
    receiver: int,
    messages: Sequence[TeamMessage | TransitReport | GroundReport],
    stamp: Time,
    phase: int = Observation.PHASE_SEARCH,
    news: PlanPacket | None = None,
) -> RadioDelivery:
    """What the relay delivered to ``receiver`` during ``step``: the senders' messages as they
    were radioed (not copied field by field), UAV reports and ground-station reports apart,
    each ordered by sent step, then sender (delayed messages from earlier steps first), and
    the transit's broadcast news (no station)."""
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
    msg.news = [] if news is None else [news]
    return msg


def command_from_msg(msg: Command) -> tuple[int, int, float, int, str]:
    """``(step, uav_id, control, plan_revision, phase)`` of a command: the wanted heading in
    45° units (search) or the turn in rad (transit); ``ValueError`` if malformed."""
    if msg.phase == Observation.PHASE_TRANSIT:
        return int(msg.step), int(msg.uav_id), float(msg.turn_rad), int(msg.plan_revision), TRANSIT
    degrees = int(msg.wanted_heading_deg)
    if degrees % 45 != 0:
        raise ValueError(f"Command from UAV {msg.uav_id}: wanted_heading_deg {degrees} is not a multiple of 45")
    return int(msg.step), int(msg.uav_id), float((degrees // 45) % 8), int(msg.plan_revision), SEARCH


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


def mission_status_to_msg(mission: Mission[Any], stamp: Time) -> MissionStatus:
    """Mission progress: the phase's step, who is live or lost, targets and credits so far."""
    scenario = mission.scenario
    world = mission.world
    msg = MissionStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.scenario = scenario.name
    msg.step = mission.step
    msg.k_max = scenario.public.k_max
    msg.state = MissionStatus.STATE_DONE if mission.done else MissionStatus.STATE_RUNNING
    msg.targets_total = len(scenario.truth.targets)
    msg.max_credits = sum(t.priority for t in scenario.truth.targets)
    msg.live_uavs = sorted(mission.live)
    msg.lost_uavs = sorted(mission.lost)
    msg.late_commands = mission.late_commands
    msg.phase = Observation.PHASE_TRANSIT if mission.phase == TRANSIT else Observation.PHASE_SEARCH
    msg.targets_found = len(world.found_step)
    msg.credits = world.credits
    return msg


def pose_to_msg(obs: SearchObservation | TransitObservation, stamp: Time) -> PoseStamped:
    """Where a UAV is at the start of a step, in frame ``map`` (REP 103: metres, 1 cell = 1 m
    with cell (x, y) centred at (x, y); yaw in radians, counter-clockwise from +x)."""
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    if isinstance(obs, TransitObservation):
        msg.pose.position.x, msg.pose.position.y = obs.pose.x + 1.0, obs.pose.y + 1.0
        msg.pose.orientation.z = math.sin(obs.pose.theta / 2)
        msg.pose.orientation.w = math.cos(obs.pose.theta / 2)
    else:
        msg.pose = cell_pose(obs.cell, obs.heading)
    return msg


#: A link delivering less than this share of what it carried is reported as degraded.
DEGRADED_LINK = 0.5


def _status(name: str, level: bytes, message: str, values: dict[str, Any]) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=level,
        name=name,
        message=message,
        hardware_id="uav_coop",
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
    )


def diagnostics_to_msg(mission: Mission[Any], node: str, stamp: Time) -> DiagnosticArray:
    """The mission's health as ``/diagnostics`` carries it: the world (``node``), each UAV
    (deadlines missed in a row: WARN; lost: ERROR), the ground station, and each directed
    link that carried messages (delivery ratio below DEGRADED_LINK: WARN)."""
    ok, warn, error = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    live, lost = mission.live, mission.lost
    msg.status.append(
        _status(
            f"{node}: mission",
            ok if not lost else warn,
            f"{mission.phase} step {mission.step}, {len(live)} of {mission.n} UAVs live"
            + (" (done)" if mission.done else ""),
            {
                "phase": mission.phase,
                "step": mission.step,
                "live_uavs": len(live),
                "lost_uavs": sorted(lost),
                "late_commands": mission.late_commands,
                "late_radio": mission.late_radio,
            },
        )
    )
    for uav in range(mission.n):
        missed = mission.missed_in_a_row(uav)
        if uav in lost:
            level, text = error, "lost: it missed its deadlines or never connected"
        elif missed:
            level, text = warn, f"missed {missed} deadline(s) in a row (lost at {mission.max_missed})"
        else:
            level, text = ok, "answering every step"
        msg.status.append(_status(f"{node}: uav{uav}", level, text, {"missed_in_a_row": missed}))
    if mission.ground_id is not None:
        msg.status.append(
            _status(
                f"{node}: ground",
                error if mission.station_lost else ok,
                "lost" if mission.station_lost else "answering every step",
                {"radio_id": mission.ground_id},
            )
        )
    for (sender, receiver), counts in sorted(mission.link_counts().items()):
        done = counts.delivered + sum(counts.dropped.values())
        if counts.sent == 0:
            continue
        ratio = counts.delivered / done if done else 1.0
        msg.status.append(
            _status(
                f"{node}: link {sender}->{receiver}",
                warn if done and ratio < DEGRADED_LINK else ok,
                f"delivered {ratio:.0%} of {done} settled messages",
                {"delivery_ratio": round(ratio, 3), **counts.to_dict()},
            )
        )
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
