"""Pure conversions between uav_coop's core types and ROS messages, for the UAV node.

Cells in messages are the paper's 1-based coordinates, in the core 0-based; headings in
messages are degrees, in the core 45° units. A malformed message raises ``ValueError``
naming the field: every message on the domain is untrusted, so each ``*_from_msg`` checks
every field it reads against the mission's :class:`Bounds` (cells on the grid, known ids,
target indices, steps within the horizon, finite numbers, matching array lengths) before
the node lets it near its state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose
from nav_msgs.msg import OccupancyGrid, Path
from visualization_msgs.msg import MarkerArray

from uav_coop import protocol, scenario_fields
from uav_coop.model import Scenario
from uav_coop.planning.dubins import Pose as DubinsPose
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan
from uav_coop.sim import wire
from uav_coop.sim.agent import TeammateView
from uav_coop.sim.mission import SEARCH, TRANSIT, SearchObservation, TransitObservation
from uav_coop.sim.nodes.uav import UavDelivery
from uav_coop.sim.radio import GroundReport as CoreGroundReport
from uav_coop.sim.radio import PlanUpdate, TeamReport, Threat, TransitReport
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    Observation,
    PlanPacket,
    RadioDelivery,
    ReferencePlan,
    TeammateEstimate,
    TeamMessage,
)
from uav_coop_msgs.msg import Threat as ThreatMsg
from uav_coop_msgs.msg import TransitReport as TransitReportMsg
from uav_coop_ros.conversions import to_msg, wire_stamp
from uav_coop_ros.raw_delivery import DeliveryView, TeamMessageView

FRAME_ID = protocol.FRAME_ID  # team_message_size counts its bytes


@dataclass(frozen=True)
class Bounds:
    """What a message of one mission can hold: cells of a ``width`` x ``height`` grid, UAV ids
    ``0..n_uavs-1`` (the ground station's is ``n_uavs``), target indices ``0..n_targets-1``
    and steps ``0..max_step``."""

    width: int
    height: int
    n_uavs: int
    n_targets: int
    max_step: int

    @classmethod
    def of(cls, scenario: Scenario) -> Bounds:
        pub = scenario.public
        transit = 0 if scenario.transit is None else scenario.transit.max_steps
        # +1: the farewell of a mission that ran to its horizon comes one step after it.
        return cls(pub.width, pub.height, len(pub.vehicles), pub.n_targets, max(pub.k_max, transit) + 1)

    @property
    def ground_id(self) -> int:
        return self.n_uavs

    def step(self, value: int, field: str) -> int:
        if not 0 <= value <= self.max_step:
            raise ValueError(f"{field}: step {value} is outside this mission (0..{self.max_step})")
        return int(value)

    def uav(self, value: int, field: str) -> int:
        if not 0 <= value < self.n_uavs:
            raise ValueError(f"{field}: {value} is not a UAV (0..{self.n_uavs - 1})")
        return int(value)

    def target(self, value: int, field: str) -> int | None:
        if value == Observation.NO_TARGET:
            return None
        if not 0 <= value < self.n_targets:
            raise ValueError(f"{field}: {value} is not a target (0..{self.n_targets - 1})")
        return int(value)

    def length(self, n: int, field: str) -> None:
        # No honest list of cells is longer than the grid has cells (a path, a resend window).
        limit = self.width * self.height * 4
        if n > limit:
            raise ValueError(f"{field}: {n} items, more than any message of this mission holds ({limit})")

    def point(self, x: float, y: float, field: str) -> tuple[float, float]:
        """A continuous 1-based position, finite and on the grid (within one cell of it)."""
        x, y = _finite(x, f"{field}.x"), _finite(y, f"{field}.y")
        if not (0.0 <= x <= self.width + 1.0 and 0.0 <= y <= self.height + 1.0):
            raise ValueError(f"{field}: ({x:g}, {y:g}) is off the {self.width}x{self.height} grid")
        return x, y


def heading_from_deg(degrees: int, field: str) -> int:
    if degrees % 45 != 0:
        raise ValueError(f"{field}: {degrees} is not a multiple of 45 degrees")
    return (degrees // 45) % 8


def cell_from_msg(x: int, y: int, field: str, bounds: Bounds) -> Cell:
    if not (1 <= x <= bounds.width and 1 <= y <= bounds.height):
        raise ValueError(f"{field}: ({x}, {y}) is not a cell of the {bounds.width}x{bounds.height} grid")
    return (x - 1, y - 1)


def observation_from_msg(msg: Observation, bounds: Bounds) -> SearchObservation:
    """A search-phase Observation; ``ValueError`` naming the first bad field."""
    return SearchObservation(
        uav=bounds.uav(msg.uav_id, "Observation.uav_id"),
        step=bounds.step(msg.step, "Observation.step"),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "Observation.cell", bounds),
        heading=heading_from_deg(int(msg.heading_deg), "Observation.heading_deg"),
        found_peak=bounds.target(msg.found_target, "Observation.found_target"),
        over=bool(msg.mission_over),
    )


def report_to_msg(report: TeamReport, stamp: Time) -> TeamMessage:
    return to_msg(TeamMessage, wire.team_message(report, wire_stamp(stamp)))


def cells_from_msg(xs: Sequence[int], ys: Sequence[int], field: str, bounds: Bounds) -> tuple[Cell, ...]:
    """Parallel 1-based coordinate arrays as 0-based cells; ``ValueError`` naming the first
    bad one. Checked in bulk: a TeamMessage carries a whole planned path."""
    if len(xs) != len(ys):
        raise ValueError(f"{field}: x and y differ in length ({len(xs)}, {len(ys)})")
    bounds.length(len(xs), field)
    if xs and (min(xs) < 1 or min(ys) < 1 or max(xs) > bounds.width or max(ys) > bounds.height):
        w, h = bounds.width, bounds.height
        bad = next(k for k, (x, y) in enumerate(zip(xs, ys, strict=True)) if not (1 <= x <= w and 1 <= y <= h))
        cell_from_msg(int(xs[bad]), int(ys[bad]), f"{field}[{bad}]", bounds)
    return tuple(zip([x - 1 for x in xs], [y - 1 for y in ys], strict=True))  # array.array items are ints


def report_from_msg(msg: TeamMessage | TeamMessageView, bounds: Bounds) -> TeamReport:
    """A teammate's report (an rclpy message or one read from a delivery's bytes: the same
    checks); ``ValueError`` naming the first bad field."""
    sender = bounds.uav(msg.sender, "TeamMessage.sender")
    if not len(msg.sensed_x) == len(msg.sensed_y) == len(msg.sensed_target):
        raise ValueError(
            f"TeamMessage from UAV {sender}: sensed_x, sensed_y and sensed_target differ in length "
            f"({len(msg.sensed_x)}, {len(msg.sensed_y)}, {len(msg.sensed_target)})"
        )
    sensed_cells = cells_from_msg(msg.sensed_x, msg.sensed_y, f"TeamMessage from UAV {sender}: sensed", bounds)
    for t in set(msg.sensed_target):
        bounds.target(t, f"TeamMessage from UAV {sender}: sensed_target")
    sensed = tuple(
        (cell, None if t == Observation.NO_TARGET else int(t))
        for cell, t in zip(sensed_cells, msg.sensed_target, strict=True)
    )
    goal = (
        None
        if (msg.goal_x, msg.goal_y) == (0, 0)
        else cell_from_msg(msg.goal_x, msg.goal_y, "TeamMessage.goal", bounds)
    )
    plan = cells_from_msg(msg.plan_x, msg.plan_y, f"TeamMessage from UAV {sender}: plan", bounds)
    return TeamReport(
        sender=sender,
        seq=int(msg.seq),
        step=bounds.step(msg.step, "TeamMessage.step"),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "TeamMessage.cell", bounds),
        heading=heading_from_deg(int(msg.heading_deg), "TeamMessage.heading_deg"),
        sensed=sensed,
        goal=goal,
        plan=plan,
    )


def ground_report_from_msg(msg: GroundReport, bounds: Bounds) -> CoreGroundReport[TeamReport]:
    """The ground station's transmission; ``ValueError`` naming the first bad field (of the
    station's own, or of a report it repeats)."""
    if msg.sender != bounds.ground_id:
        raise ValueError(f"GroundReport.sender: {msg.sender} is not the ground station ({bounds.ground_id})")
    bounds.length(len(msg.relayed), "GroundReport.relayed")
    relayed = []
    for k, team_msg in enumerate(msg.relayed):
        try:
            relayed.append(report_from_msg(team_msg, bounds))
        except ValueError as exc:
            raise ValueError(f"GroundReport {msg.seq}: relayed[{k}]: {exc}") from None
    return CoreGroundReport(
        sender=int(msg.sender),
        seq=int(msg.seq),
        step=bounds.step(msg.step, "GroundReport.step"),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "GroundReport.cell", bounds),
        relayed=tuple(relayed),
    )


def command_to_msg(plan: Plan, step: int, stamp: Time) -> Command:
    return to_msg(Command, wire.command(plan, step, wire_stamp(stamp)))


def belief_to_msg(belief: SearchBelief, stamp: Time) -> OccupancyGrid:
    """The UAV's surrogate map ``Mp(k)`` as an occupancy grid (:func:`uav_coop.sim.wire.belief`)."""
    return to_msg(OccupancyGrid, wire.belief(belief, wire_stamp(stamp)))


def cell_pose(cell: Cell, heading: int) -> Pose:
    """A 0-based cell and heading (45° units) as a pose in metres (:func:`uav_coop.sim.wire.cell_pose`)."""
    return to_msg(Pose, wire.cell_pose(cell, heading))


def plan_to_msg(plan: Plan, stamp: Time) -> Path:
    """The planned trajectory as a path of cell centres (metres = 1-based cells)."""
    return to_msg(Path, wire.plan_path(plan, wire_stamp(stamp)))


def teammate_estimate_to_msg(view: TeammateView, observer: int, stamp: Time) -> TeammateEstimate:
    return to_msg(TeammateEstimate, wire.teammate_estimate(view, observer, wire_stamp(stamp)))


def teammate_markers(views: Sequence[TeammateView], observer: int, step: int, stamp: Time) -> MarkerArray:
    """An arrow per teammate where this UAV plans it, and a label with how old its news is
    (:func:`uav_coop.sim.wire.teammate_markers`)."""
    return to_msg(MarkerArray, wire.teammate_markers(views, observer, step, wire_stamp(stamp)))


# --- transit (ingress) phase ------------------------------------------------------------------


def _finite(value: float, field: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{field}: {value} is not a finite number")
    return value


def threat_from_msg(msg: ThreatMsg, field: str, bounds: Bounds) -> Threat:
    """A threat: its centre on the grid, its intensity and radius in a scenario's ranges (an
    absurd one would overflow the risk sums of whoever plans around it)."""
    for kind in ("intensity", "radius"):
        problem = scenario_fields.hazard_problem(kind, _finite(getattr(msg, kind), f"{field}.{kind}"))
        if problem is not None:
            raise ValueError(f"{field}.{kind}: {problem}")
    x, y = bounds.point(msg.centre_x, msg.centre_y, f"{field}.centre")
    return Threat((x - 1.0, y - 1.0), float(msg.intensity), float(msg.radius))


def threat_to_msg(threat: Threat) -> ThreatMsg:
    return to_msg(ThreatMsg, wire.threat(threat))


def _pose_from_fields(x: float, y: float, theta: float, field: str, bounds: Bounds) -> DubinsPose:
    px, py = bounds.point(x, y, field)
    return DubinsPose(px - 1.0, py - 1.0, _finite(theta, f"{field}.heading_rad"))


def transit_observation_from_msg(msg: Observation, bounds: Bounds) -> TransitObservation:
    """A transit-phase Observation (the pose in 0-based cells and radians)."""
    return TransitObservation(
        uav=bounds.uav(msg.uav_id, "Observation.uav_id"),
        step=bounds.step(msg.step, "Observation.step"),
        pose=_pose_from_fields(msg.x, msg.y, msg.heading_rad, "Observation", bounds),
        arrived=bool(msg.arrived),
        threat=threat_from_msg(msg.threat[0], "Observation.threat[0]", bounds) if msg.threat else None,
        over=bool(msg.mission_over),
    )


def transit_report_to_msg(report: TransitReport, stamp: Time) -> TransitReportMsg:
    return to_msg(TransitReportMsg, wire.transit_report(report, wire_stamp(stamp)))


def transit_report_from_msg(msg: TransitReportMsg, bounds: Bounds) -> TransitReport:
    """A UAV's transit report; ``ValueError`` naming the field if it is malformed."""
    return TransitReport(
        sender=bounds.uav(msg.sender, "TransitReport.sender"),
        step=bounds.step(msg.step, "TransitReport.step"),
        pose=_pose_from_fields(msg.x, msg.y, msg.heading_rad, "TransitReport", bounds),
        arrived=bool(msg.arrived),
        threat=threat_from_msg(msg.threat[0], "TransitReport.threat[0]", bounds) if msg.threat else None,
    )


def path_cells(path: Path, field: str, bounds: Bounds) -> tuple[Cell, ...]:
    """A reference path's cells, 0-based (its poses stand on 1-based cell centres)."""
    bounds.length(len(path.poses), field)
    cells = []
    for k, pose in enumerate(path.poses):
        x, y = pose.pose.position.x, pose.pose.position.y
        if not (math.isfinite(x) and math.isfinite(y)) or not (
            0.5 <= x < bounds.width + 0.5 and 0.5 <= y < bounds.height + 0.5
        ):
            raise ValueError(
                f"{field}.poses[{k}]: ({x}, {y}) is not on a cell of the {bounds.width}x{bounds.height} grid"
            )
        cells.append((round(x) - 1, round(y) - 1))
    if not cells:
        raise ValueError(f"{field}: an empty path")
    return tuple(cells)


def plan_update_from_msg(msg: ReferencePlan, bounds: Bounds) -> PlanUpdate:
    """The station's plan as radioed (or latched): revision, each UAV's path, the threats."""
    if len(msg.uav_ids) != len(msg.paths):
        raise ValueError(f"ReferencePlan: {len(msg.uav_ids)} uav_ids for {len(msg.paths)} paths")
    bounds.length(len(msg.threats), "ReferencePlan.threats")
    paths = {}
    for k, (uav, path) in enumerate(zip(msg.uav_ids, msg.paths, strict=True)):
        paths[bounds.uav(uav, f"ReferencePlan.uav_ids[{k}]")] = path_cells(path, f"ReferencePlan.paths[{k}]", bounds)
    threats = tuple(threat_from_msg(t, f"ReferencePlan.threats[{k}]", bounds) for k, t in enumerate(msg.threats))
    return PlanUpdate(
        int(msg.revision), paths, threats, None, bounds.step(msg.planned_step, "ReferencePlan.planned_step")
    )


def plan_update_to_packet(update: PlanUpdate, planning_ms: float) -> PlanPacket:
    """The replan as the station radios it: cell lists in UAV order, 1-based."""
    return to_msg(PlanPacket, wire.plan_packet(update, planning_ms))


def plan_update_from_packet(msg: PlanPacket, bounds: Bounds, broadcast: bool = False) -> PlanUpdate:
    """The station's plan as radioed (``broadcast``: the news every UAV has at once, in a
    mission without a station); ``ValueError`` naming the field if it is malformed."""
    ends = [int(e) for e in msg.path_ends]
    if len(ends) != len(msg.uav_ids) or len(msg.cells_x) != len(msg.cells_y):
        raise ValueError(
            f"PlanPacket: {len(msg.uav_ids)} uav_ids, {len(ends)} path_ends, "
            f"{len(msg.cells_x)} cells_x and {len(msg.cells_y)} cells_y do not match"
        )
    bounds.length(len(msg.threats), "PlanPacket.threats")
    paths, start = {}, 0
    for k, (uav, end) in enumerate(zip(msg.uav_ids, ends, strict=True)):
        uav_id = bounds.uav(uav, f"PlanPacket.uav_ids[{k}]")
        if not start < end <= len(msg.cells_x):
            raise ValueError(f"PlanPacket.path_ends[{k}]: {end} does not end a non-empty path after cell {start}")
        paths[uav_id] = cells_from_msg(msg.cells_x[start:end], msg.cells_y[start:end], f"PlanPacket path {k}", bounds)
        start = end
    threats = tuple(threat_from_msg(t, f"PlanPacket.threats[{k}]", bounds) for k, t in enumerate(msg.threats))
    planned = bounds.step(msg.planned_step, "PlanPacket.planned_step")
    return PlanUpdate(int(msg.revision), paths, threats, None, planned, broadcast)


def curve_to_msg(points: np.ndarray, stamp: Time) -> Path:
    """The curve a UAV flies (points in 0-based cells, shape (n, 2)) as a path in the map
    frame (:func:`uav_coop.sim.wire.curve`)."""
    return to_msg(Path, wire.curve(points, wire_stamp(stamp)))


def transit_command_to_msg(uav_id: int, step: int, turn: float, revision: int, stamp: Time) -> Command:
    return to_msg(Command, wire.transit_command(uav_id, step, turn, revision, wire_stamp(stamp)))


PHASE_NAMES = {Observation.PHASE_SEARCH: SEARCH, Observation.PHASE_TRANSIT: TRANSIT}


def join_answer_to_msg(uav: int, stamp: Time) -> Command:
    """UAV ``uav``'s answer to the world's probe (unsigned): the world's messages reach it,
    and its own reach the world."""
    msg = Command(step=0, uav_id=uav, phase=Observation.PHASE_JOIN)
    msg.header.stamp = stamp
    return msg


def delivery_from_msg(msg: RadioDelivery | DeliveryView, bounds: Bounds, revision: int = 0) -> UavDelivery:
    """A RadioDelivery as the UAV protocol reads it, every part checked: the world relays only
    messages it has checked, so one with any malformed part is not the world's and raises
    ``ValueError`` (refused whole). The station's plans of a revision not above ``revision``
    (the one the UAV flies) are no news and are left out unread."""
    phase = PHASE_NAMES.get(int(msg.phase), f"phase {msg.phase}")
    if phase == TRANSIT:
        return UavDelivery(
            int(msg.step),
            phase,
            int(msg.receiver),
            transit_reports=tuple(transit_report_from_msg(r, bounds) for r in msg.transit_reports),
            news=tuple(plan_update_from_packet(p, bounds, broadcast=True) for p in msg.news),
            plans=tuple(
                plan_update_from_packet(plan, bounds)
                for beacon in msg.ground_reports
                for plan in beacon.plan
                if plan.revision > revision
            ),
        )
    return UavDelivery(
        int(msg.step),
        phase,
        int(msg.receiver),
        reports=tuple(report_from_msg(m, bounds) for m in msg.messages),
        grounds=tuple(ground_report_from_msg(g, bounds) for g in msg.ground_reports),
    )
