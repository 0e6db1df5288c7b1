"""Pure conversions between uav_coop's core types and ROS messages, for the ground node.

Cells in messages are the paper's 1-based coordinates, in the core 0-based. The station
repeats the UAVs' ``TeamMessage``s as they arrived: they are never converted.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The UAVs' conversions: the ground node reads their reports (transit_report_from_msg).
from uav_agent.conversions import curve_to_msg, threat_to_msg, transit_report_from_msg  # noqa: F401
from uav_coop import protocol
from uav_coop.planning.pareto import ParetoSolution
from uav_coop.protocol import QosSpec
from uav_coop.sim.ground import GroundReport as CoreGroundReport
from uav_coop.sim.transit import PlanUpdate, Threat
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


def uplink_from_msg(msg: RadioDelivery, station_id: int, n_uavs: int) -> list[TeamMessage]:
    """The UAV reports a delivery to the station holds; ``ValueError`` naming what is wrong
    if it is not the station's or carries a sender outside the team."""
    if msg.receiver != station_id:
        raise ValueError(f"RadioDelivery.receiver: {msg.receiver} is not the ground station ({station_id})")
    for k, team_msg in enumerate(msg.messages):
        if not 0 <= team_msg.sender < n_uavs:
            raise ValueError(f"RadioDelivery.messages[{k}].sender: {team_msg.sender} is not a UAV (0..{n_uavs - 1})")
    return list(msg.messages)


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


def plan_update_to_packet(update: PlanUpdate, planning_ms: float) -> PlanPacket:
    """The replan as the station radios it: cell lists in UAV order, 1-based."""
    msg = PlanPacket()
    msg.revision = update.revision
    msg.planned_step = update.planned_step
    msg.planning_ms = float(planning_ms)
    ids = sorted(update.paths)
    msg.uav_ids = ids
    ends, xs, ys = [], [], []
    for uav in ids:
        for x, y in update.paths[uav]:
            xs.append(x + 1)
            ys.append(y + 1)
        ends.append(len(xs))
    msg.path_ends, msg.cells_x, msg.cells_y = ends, xs, ys
    msg.threats = [threat_to_msg(t) for t in update.threats]
    return msg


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
