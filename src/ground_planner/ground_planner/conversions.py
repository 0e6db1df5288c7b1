"""Pure conversions between uav_coop's core types and ROS messages, for the ground node.

Cells in messages are the paper's 1-based coordinates, in the core 0-based. The station
repeats the UAVs' ``TeamMessage``s as they arrived: they are never converted.
"""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time
from nav_msgs.msg import Path

# The UAVs' conversions: the ground node reads their reports as a UAV does.
from uav_agent.conversions import (  # noqa: F401
    PHASE_NAMES,
    Bounds,
    curve_to_msg,
    plan_update_to_packet,
    report_from_msg,
    threat_to_msg,
    transit_report_from_msg,
)
from uav_coop import protocol
from uav_coop.planning.pareto import ParetoSolution
from uav_coop.sim import wire
from uav_coop.sim.nodes.station import StationDelivery
from uav_coop.sim.radio import GroundReport as CoreGroundReport
from uav_coop.sim.radio import PlanUpdate, Threat
from uav_coop_msgs.msg import (
    GroundReport,
    Observation,
    ParetoFront,
    PlanPacket,
    RadioDelivery,
    ReferencePlan,
    TeamMessage,
)
from uav_coop_ros.conversions import to_msg, wire_stamp

FRAME_ID = protocol.FRAME_ID  # ground_report_size counts its bytes


def join_answer_to_msg(station_id: int, stamp: Time) -> GroundReport:
    """The station's answer to the world's probe (unsigned): their links work both ways."""
    msg = GroundReport(sender=station_id, phase=protocol.PHASE_JOIN)
    msg.header.stamp = stamp
    return msg


def ground_report_to_msg(report: CoreGroundReport[TeamMessage], stamp: Time) -> GroundReport:
    return to_msg(GroundReport, wire.ground_report(report, wire_stamp(stamp)))


def uplink_from_msg(msg: RadioDelivery, station_id: int, bounds: Bounds) -> tuple[list[TeamMessage], list[str]]:
    """The UAV reports a delivery to the station holds, each checked as a UAV checks it (the
    station repeats them to the team unchanged), and why it refused the others. ``ValueError``
    if the delivery is not the station's or not of this mission."""
    if msg.receiver != station_id:
        raise ValueError(f"RadioDelivery.receiver: {msg.receiver} is not the ground station ({station_id})")
    bounds.step(msg.step, "RadioDelivery.step")
    bounds.length(len(msg.messages), "RadioDelivery.messages")
    good, refused = [], []
    for k, team_msg in enumerate(msg.messages):
        try:
            report_from_msg(team_msg, bounds)
        except ValueError as exc:
            refused.append(f"messages[{k}]: {exc}")
            continue
        good.append(team_msg)
    return good, refused


def station_delivery_from_msg(msg: RadioDelivery, station_id: int, bounds: Bounds) -> tuple[StationDelivery, list[str]]:
    """A delivery to the station as its protocol reads it, and why it refused some of the
    reports in it (each is checked as a UAV checks it). The search's UAV reports are kept as
    received (the station repeats them unchanged). ``ValueError`` if the delivery is not the
    station's or not of this mission."""
    if msg.phase == Observation.PHASE_TRANSIT:
        reports, refused = [], []
        for k, radio in enumerate(msg.transit_reports):  # in the order heard: the first threat report replans
            try:
                reports.append(transit_report_from_msg(radio, bounds))
            except ValueError as exc:
                refused.append(f"transit_reports[{k}]: {exc}")
        phase = PHASE_NAMES[Observation.PHASE_TRANSIT]
        return StationDelivery(int(msg.step), phase, int(msg.receiver), transit_reports=tuple(reports)), refused
    good, refused = uplink_from_msg(msg, station_id, bounds)
    phase = PHASE_NAMES.get(int(msg.phase), f"phase {msg.phase}")
    return StationDelivery(int(msg.step), phase, int(msg.receiver), reports=tuple(good)), refused


def reference_path_to_msg(cells: Sequence[tuple[int, int]], stamp: Time) -> Path:
    """A reference path through cell centres (:func:`uav_coop.sim.wire.reference_path`)."""
    return to_msg(Path, wire.reference_path(cells, wire_stamp(stamp)))


def reference_plan_to_msg(
    solution: ParetoSolution,
    revision: int,
    stamp: Time,
    uav_ids: Sequence[int] | None = None,
    threats: Sequence[Threat] = (),
    planned_step: int = 0,
    planning_ms: float = 0.0,
) -> ReferencePlan:
    """A plan of ``uav_ids`` (all UAVs, in order, if ``None``)."""
    plan = wire.reference_plan(solution, revision, wire_stamp(stamp), uav_ids, threats, planned_step, planning_ms)
    return to_msg(ReferencePlan, plan)


def plan_update_to_msg(update: PlanUpdate, stamp: Time, planning_ms: float) -> ReferencePlan:
    """The station's replan (it covers the UAVs still flying, in id order)."""
    return to_msg(ReferencePlan, wire.plan_update(update, wire_stamp(stamp), planning_ms))


def transit_ground_report_to_msg(
    sender: int, seq: int, step: int, cell: tuple[int, int], plan: PlanPacket | None, stamp: Time
) -> GroundReport:
    """The station's transit packet for ``step``: its current plan, if it has one."""
    return to_msg(GroundReport, wire.transit_ground_report(sender, seq, step, cell, plan, wire_stamp(stamp)))


def pareto_front_to_msg(front: Sequence[ParetoSolution], sweep_size: int, stamp: Time) -> ParetoFront:
    return to_msg(ParetoFront, wire.pareto_front(front, sweep_size, wire_stamp(stamp)))
