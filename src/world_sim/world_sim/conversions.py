"""Pure conversions between uav_coop's core types and ROS messages, for the world node.

Cells in messages are the paper's 1-based coordinates; headings are degrees. What the world
publishes is built once, in the core (:mod:`uav_coop.sim.wire`, which the in-process
recording encodes too); these fill the rclpy messages from it and read what comes in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from uav_coop import protocol
from uav_coop.model import Scenario
from uav_coop.search.kinematics import Cell
from uav_coop.sim import wire
from uav_coop.sim.mission import SEARCH, TRANSIT, Mission, SearchObservation, TransitObservation
from uav_coop.sim.radio import GroundHeader, PlanRecord, ReportHeader, TransitHeader
from uav_coop.sim.relay import LinkCounts
from uav_coop.sim.transit.world import TransitWorld
from uav_coop.sim.world import World
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    Heartbeat,
    LinkStats,
    MissionStatus,
    Observation,
    PlanPacket,
    RadioDelivery,
    TeamMessage,
    TransitReport,
)
from uav_coop_ros import splice
from uav_coop_ros.auth import Keyring
from uav_coop_ros.conversions import to_msg, wire_stamp

FRAME_ID = protocol.FRAME_ID


def clock_to_msg(step: int, step_period_s: float) -> Clock:
    return to_msg(Clock, wire.clock(wire.stamp(step, step_period_s)))


def search_observation_to_msg(obs: SearchObservation, stamp: Time) -> Observation:
    return to_msg(Observation, wire.search_observation(obs, wire_stamp(stamp)))


def transit_observation_to_msg(obs: TransitObservation, stamp: Time) -> Observation:
    """A transit-phase observation (:func:`uav_coop.sim.wire.transit_observation`)."""
    return to_msg(Observation, wire.transit_observation(obs, wire_stamp(stamp)))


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
    were radioed (not copied field by field), in :func:`uav_coop.sim.wire.radio_delivery`'s
    order."""
    return to_msg(RadioDelivery, wire.radio_delivery(step, receiver, messages, _kind, wire_stamp(stamp), phase, news))


def _kind(msg: TeamMessage | TransitReport | GroundReport) -> str:
    return "transit" if isinstance(msg, TransitReport) else "ground" if isinstance(msg, GroundReport) else "team"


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
    return to_msg(LinkStats, wire.link_stats(sender, receiver, step, counts, wire_stamp(stamp)))


def join_probe_to_msg(uav: int, stamp: Time) -> Observation:
    """The world's probe to UAV ``uav`` before the mission (unsigned): it answers with
    :func:`uav_agent.conversions.join_answer_to_msg` on its command topic."""
    msg = Observation(step=0, uav_id=uav, phase=protocol.PHASE_JOIN)
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    return msg


def station_probe_to_msg(station_id: int, stamp: Time) -> RadioDelivery:
    """The world's probe to the station before the mission (unsigned), on its radio_in."""
    msg = RadioDelivery(step=0, receiver=station_id, phase=protocol.PHASE_JOIN)
    msg.header.stamp = stamp
    return msg


def heartbeat_to_msg(started_ns: int, sequence: int, stamp: Time) -> Heartbeat:
    """The world's ``sequence``-th heartbeat since it started (wall ns); unsigned."""
    msg = Heartbeat(started_ns=started_ns, sequence=sequence)
    msg.header.stamp = stamp
    return msg


def mission_status_to_msg(mission: Mission[Any], stamp: Time) -> MissionStatus:
    """Mission progress: the phase's step, who is live or lost, targets and credits so far."""
    return to_msg(MissionStatus, wire.mission_status(mission, wire_stamp(stamp)))


def pose_to_msg(obs: SearchObservation | TransitObservation, stamp: Time) -> PoseStamped:
    """Where a UAV is at the start of a step, in frame ``map`` (:func:`uav_coop.sim.wire.pose`)."""
    return to_msg(PoseStamped, wire.pose(obs, wire_stamp(stamp)))


def diagnostics_to_msg(mission: Mission[Any], node: str, stamp: Time) -> DiagnosticArray:
    """The mission's health as ``/diagnostics`` carries it (:func:`uav_coop.sim.wire.diagnostics`)."""
    msg = wire.diagnostics(mission, node, wire_stamp(stamp))
    for status in msg["status"]:
        status["level"] = bytes([status["level"]])  # rosidl's byte fields take bytes
    return to_msg(DiagnosticArray, msg)


def transit_markers(world: TransitWorld, stamp: Time, moving_only: bool = False) -> MarkerArray:
    """Ground truth of the transit for a viewer (:func:`uav_coop.sim.wire.transit_markers`)."""
    return to_msg(MarkerArray, wire.transit_markers(world, wire_stamp(stamp), moving_only))


def truth_markers(scenario: Scenario, world: World, stamp: Time, moving_only: bool = False) -> MarkerArray:
    """Ground truth for a viewer (:func:`uav_coop.sim.wire.truth_markers`)."""
    return to_msg(MarkerArray, wire.truth_markers(scenario, world, wire_stamp(stamp), moving_only))


@dataclass(frozen=True)
class Radioed:
    """A UAV's TeamMessage as the engine relays it: the message (what tags and checks read)
    and its serialized bytes (what the deliveries carry)."""

    msg: TeamMessage
    raw: bytes


def delivery_out(
    keys: Keyring, role: str, step: int, receiver: int, payloads: list[Any], stamp: Any, phase: int, news: Any
) -> bytes:
    """What the world publishes for one receiver: its RadioDelivery as bytes, the UAVs'
    TeamMessages spliced in as they came (``Radioed``), sealed for ``role``'s link over
    those bytes (``Keyring.seal``): a UAV checks one tag, the world's, before decoding."""
    radioed = [p for p in payloads if isinstance(p, Radioed)]
    if not radioed:
        delivery = radio_delivery_to_msg(step, receiver, payloads, stamp, phase, news)
        return keys.seal(bytes(serialize_message(delivery)), RadioDelivery, role)
    # The shell holds the rest; the reports go in as bytes, in radio_delivery's order (by
    # sent step, then sender: a stable sort of the same list), never as rclpy objects.
    shell = radio_delivery_to_msg(
        step, receiver, [p for p in payloads if not isinstance(p, Radioed)], stamp, phase, news
    )
    team = sorted(radioed, key=lambda p: (p.msg.step, p.msg.sender))
    return keys.seal(splice.delivery_bytes(shell, [p.raw for p in team]), RadioDelivery, role)
