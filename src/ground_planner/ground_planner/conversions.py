"""Pure conversions between uav_coop's core types and ROS messages, for the ground node.

Cells in messages are the paper's 1-based coordinates, in the core 0-based. The station
repeats the UAVs' ``TeamMessage``s as they arrived: they are never converted.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Path

# The UAVs' conversions: the ground node reads their reports as a UAV does.
from uav_agent.conversions import (  # noqa: F401
    Bounds,
    curve_to_msg,
    plan_update_to_packet,
    report_from_msg,
    threat_to_msg,
    transit_report_from_msg,
)
from uav_coop import protocol
from uav_coop.planning.pareto import ParetoSolution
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

FRAME_ID = protocol.FRAME_ID  # ground_report_size counts its bytes


def ground_report_to_msg(report: CoreGroundReport[TeamMessage], stamp: Time) -> GroundReport:
    msg = GroundReport()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.sender = report.sender
    msg.seq = report.seq
    msg.step = report.step
    msg.cell_x, msg.cell_y = report.cell[0] + 1, report.cell[1] + 1
    msg.relayed = list(report.relayed)
    return msg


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


def reference_path_to_msg(cells: Sequence[tuple[int, int]], stamp: Time) -> Path:
    """A reference path through cell centres: 1-based cell (x, y) at (x, y) metres, as the
    UAVs' belief grids; each pose faces the next cell (the last keeps the previous yaw)."""
    return curve_to_msg(np.asarray(cells, dtype=float).reshape(-1, 2), stamp)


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
    msg = ReferencePlan()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.revision = revision
    msg.lambdas = [float(v) for v in solution.lambdas]
    msg.objectives = [float(v) for v in solution.objectives]
    msg.survival = [float(v) for v in solution.survival]
    msg.potential = float(solution.potential)
    msg.paths = [reference_path_to_msg(p, stamp) for p in solution.paths]
    msg.threats = [threat_to_msg(t) for t in threats]
    msg.planned_step = planned_step
    msg.planning_ms = float(planning_ms)
    msg.uav_ids = list(range(len(solution.paths)) if uav_ids is None else uav_ids)
    return msg


def plan_update_to_msg(update: PlanUpdate, stamp: Time, planning_ms: float) -> ReferencePlan:
    """The station's replan (it covers the UAVs still flying, in id order)."""
    assert update.solution is not None
    return reference_plan_to_msg(
        update.solution, update.revision, stamp, sorted(update.paths), update.threats, update.planned_step, planning_ms
    )


def transit_ground_report_to_msg(
    sender: int, seq: int, step: int, cell: tuple[int, int], plan: PlanPacket | None, stamp: Time
) -> GroundReport:
    """The station's transit packet for ``step``: its current plan, if it has one."""
    msg = GroundReport()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.phase = Observation.PHASE_TRANSIT
    msg.sender = sender
    msg.seq = seq
    msg.step = step
    msg.cell_x, msg.cell_y = cell[0] + 1, cell[1] + 1
    msg.plan = [] if plan is None else [plan]
    return msg


def pareto_front_to_msg(front: Sequence[ParetoSolution], sweep_size: int, stamp: Time) -> ParetoFront:
    msg = ParetoFront()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.sweep_size = sweep_size
    msg.solutions = [reference_plan_to_msg(s, 0, stamp) for s in front]
    return msg
