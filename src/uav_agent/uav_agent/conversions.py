"""Pure conversions between uav_coop's core types and ROS messages, for the UAV node.

Cells in messages are the paper's 1-based coordinates, in the core 0-based; headings in
messages are degrees, in the core 45° units. A malformed message raises ``ValueError``
naming the field.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import Marker, MarkerArray

from uav_coop import protocol
from uav_coop.protocol import QosSpec
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan
from uav_coop.sim.agent import TeammateView, TeamReport
from uav_coop.sim.ground import GroundReport as CoreGroundReport
from uav_coop_msgs.msg import Command, GroundReport, Observation, TeammateEstimate, TeamMessage

FRAME_ID = protocol.FRAME_ID  # team_message_size counts its bytes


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


def heading_from_deg(degrees: int, field: str) -> int:
    if degrees % 45 != 0:
        raise ValueError(f"{field}: {degrees} is not a multiple of 45 degrees")
    return (degrees // 45) % 8


def cell_from_msg(x: int, y: int, field: str) -> Cell:
    if x < 1 or y < 1:
        raise ValueError(f"{field}: ({x}, {y}) is not a 1-based grid cell")
    return (x - 1, y - 1)


@dataclass(frozen=True)
class ObservationData:
    step: int
    uav_id: int
    cell: Cell  # 0-based
    heading: int  # 45° units
    found_peak: int | None
    mission_over: bool


def observation_from_msg(msg: Observation) -> ObservationData:
    found = None if msg.found_target == Observation.NO_TARGET else int(msg.found_target)
    return ObservationData(
        step=int(msg.step),
        uav_id=int(msg.uav_id),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "Observation.cell"),
        heading=heading_from_deg(int(msg.heading_deg), "Observation.heading_deg"),
        found_peak=found,
        mission_over=bool(msg.mission_over),
    )


def report_to_msg(report: TeamReport, stamp: Time) -> TeamMessage:
    msg = TeamMessage()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.sender = report.sender
    msg.seq = report.seq
    msg.step = report.step
    msg.cell_x, msg.cell_y = report.cell[0] + 1, report.cell[1] + 1
    msg.heading_deg = report.heading * 45
    msg.sensed_x = [c[0] + 1 for c, _ in report.sensed]
    msg.sensed_y = [c[1] + 1 for c, _ in report.sensed]
    msg.sensed_target = [Observation.NO_TARGET if f is None else f for _, f in report.sensed]
    if report.goal is not None:
        msg.goal_x, msg.goal_y = report.goal[0] + 1, report.goal[1] + 1
    msg.plan_x = [c[0] + 1 for c in report.plan]
    msg.plan_y = [c[1] + 1 for c in report.plan]
    return msg


def cells_from_msg(xs: Sequence[int], ys: Sequence[int], field: str) -> tuple[Cell, ...]:
    """Parallel 1-based coordinate arrays as 0-based cells; ``ValueError`` naming the first
    bad one. Checked in bulk: a TeamMessage carries a whole planned path."""
    if len(xs) != len(ys):
        raise ValueError(f"{field}: x and y differ in length ({len(xs)}, {len(ys)})")
    if xs and (min(xs) < 1 or min(ys) < 1):
        bad = next(k for k, (x, y) in enumerate(zip(xs, ys, strict=True)) if x < 1 or y < 1)
        cell_from_msg(int(xs[bad]), int(ys[bad]), f"{field}[{bad}]")
    return tuple(zip([x - 1 for x in xs], [y - 1 for y in ys], strict=True))  # array.array items are ints


def report_from_msg(msg: TeamMessage) -> TeamReport:
    if not len(msg.sensed_x) == len(msg.sensed_y) == len(msg.sensed_target):
        raise ValueError(
            f"TeamMessage from UAV {msg.sender}: sensed_x, sensed_y and sensed_target differ in length "
            f"({len(msg.sensed_x)}, {len(msg.sensed_y)}, {len(msg.sensed_target)})"
        )
    sensed_cells = cells_from_msg(msg.sensed_x, msg.sensed_y, f"TeamMessage from UAV {msg.sender}: sensed")
    sensed = tuple(
        (cell, None if t == Observation.NO_TARGET else int(t))
        for cell, t in zip(sensed_cells, msg.sensed_target, strict=True)
    )
    goal = None if (msg.goal_x, msg.goal_y) == (0, 0) else cell_from_msg(msg.goal_x, msg.goal_y, "TeamMessage.goal")
    plan = cells_from_msg(msg.plan_x, msg.plan_y, f"TeamMessage from UAV {msg.sender}: plan")
    return TeamReport(
        sender=int(msg.sender),
        seq=int(msg.seq),
        step=int(msg.step),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "TeamMessage.cell"),
        heading=heading_from_deg(int(msg.heading_deg), "TeamMessage.heading_deg"),
        sensed=sensed,
        goal=goal,
        plan=plan,
    )


def ground_report_from_msg(msg: GroundReport) -> CoreGroundReport[TeamReport]:
    """The ground station's transmission; ``ValueError`` naming the first bad field (of the
    station's own, or of a report it repeats)."""
    relayed = []
    for k, team_msg in enumerate(msg.relayed):
        try:
            relayed.append(report_from_msg(team_msg))
        except ValueError as exc:
            raise ValueError(f"GroundReport {msg.seq}: relayed[{k}]: {exc}") from None
    return CoreGroundReport(
        sender=int(msg.sender),
        seq=int(msg.seq),
        step=int(msg.step),
        cell=cell_from_msg(msg.cell_x, msg.cell_y, "GroundReport.cell"),
        relayed=tuple(relayed),
    )


def command_to_msg(plan: Plan, step: int, stamp: Time) -> Command:
    msg = Command()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.step = step
    msg.uav_id = plan.vehicle_id
    msg.wanted_heading_deg = plan.wanted_heading * 45
    msg.goal_x, msg.goal_y = plan.goal[0] + 1, plan.goal[1] + 1
    msg.behaviour = plan.behaviour
    return msg


def belief_to_msg(belief: SearchBelief, stamp: Time) -> OccupancyGrid:
    """The UAV's surrogate map ``Mp(k)`` as an occupancy grid: 0..100, scaled to the map's
    maximum (100 = the most likely cell). One cell per metre; cell (x, y) (1-based) is
    centred at (x, y) m, so the origin is (0.5, 0.5)."""
    mp = belief.prior()
    top = float(mp.max())
    scaled = np.zeros_like(mp) if top <= 0 else np.rint(100.0 * mp / top)
    msg = OccupancyGrid()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.info.map_load_time = stamp
    msg.info.resolution = 1.0
    msg.info.width = belief.width
    msg.info.height = belief.height
    msg.info.origin.position.x = 0.5
    msg.info.origin.position.y = 0.5
    msg.info.origin.orientation.w = 1.0
    # OccupancyGrid is row-major with x fastest: data[y * width + x]; our arrays are [x, y].
    msg.data = scaled.T.astype(np.int8).ravel().tolist()
    return msg


def cell_pose(cell: Cell, heading: int) -> Pose:
    """A 0-based cell and heading (45° units) as a pose in metres: the cell's centre
    (1-based coordinates) and the heading as a yaw quaternion."""
    pose = Pose()
    pose.position.x = float(cell[0] + 1)
    pose.position.y = float(cell[1] + 1)
    yaw = heading * math.pi / 4
    pose.orientation.z = math.sin(yaw / 2)
    pose.orientation.w = math.cos(yaw / 2)
    return pose


def plan_to_msg(plan: Plan, stamp: Time) -> Path:
    """The planned trajectory as a path of cell centres (metres = 1-based cells)."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    cells = (plan.start.cell, *plan.trajectory)
    headings = [plan.start.heading]
    for a, b in itertools.pairwise(cells):
        headings.append(round(math.atan2(b[1] - a[1], b[0] - a[0]) / (math.pi / 4)) % 8)
    for cell, heading in zip(cells, headings, strict=True):
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose = cell_pose(cell, heading)
        msg.poses.append(pose)
    return msg


def teammate_estimate_to_msg(view: TeammateView, observer: int, stamp: Time) -> TeammateEstimate:
    msg = TeammateEstimate()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.observer = observer
    msg.teammate = view.teammate
    msg.policy = view.policy
    msg.last_update_step = view.last_update_step
    msg.last_report_step = view.last_report_step
    msg.predicted_state = view.predicted_state
    msg.predicted_interval = float(view.predicted_interval)
    msg.markov_order = view.markov_order
    msg.state_probabilities = list(view.state_probabilities)
    msg.cell_x, msg.cell_y = view.planned.cell[0] + 1, view.planned.cell[1] + 1
    msg.heading_deg = view.planned.heading * 45
    r = view.reception
    msg.received, msg.gaps, msg.duplicates, msg.reordered = r.received, r.gaps, r.duplicates, r.reordered
    return msg


def teammate_markers(views: Sequence[TeammateView], observer: int, step: int, stamp: Time) -> MarkerArray:
    """An arrow per teammate at the pose this UAV plans it at (cell centres in metres, as the
    belief grid), and a label with how old its news is; namespace ``uav<observer>``. The
    ground station's link (``policy == "ground"``) is a cube at the station."""
    out = MarkerArray()
    for view in views:
        cell, heading = view.planned.cell, view.planned.heading
        arrow = Marker()
        arrow.header.stamp = stamp
        arrow.header.frame_id = FRAME_ID
        arrow.ns = f"uav{observer}/teammates"
        arrow.id = 2 * view.teammate
        ground = view.policy == "ground"
        arrow.type = Marker.CUBE if ground else Marker.ARROW
        arrow.action = Marker.ADD
        arrow.pose = cell_pose(cell, heading)
        arrow.scale.x, arrow.scale.y, arrow.scale.z = (1.5, 1.5, 1.5) if ground else (2.0, 0.4, 0.4)
        stale = view.last_report_step < step
        arrow.color.r, arrow.color.g, arrow.color.b, arrow.color.a = (
            (1.0, 0.5, 0.0, 0.9) if stale else (0.0, 0.6, 1.0, 0.9)
        )
        label = Marker()
        label.header = arrow.header
        label.ns = arrow.ns
        label.id = 2 * view.teammate + 1
        label.type = Marker.TEXT_VIEW_FACING
        label.action = Marker.ADD
        label.pose.position.x, label.pose.position.y, label.pose.position.z = (
            arrow.pose.position.x,
            arrow.pose.position.y + 1.5,
            1.0,
        )
        label.scale.z = 1.2
        age = "never heard" if view.last_report_step < 0 else f"{step - view.last_report_step} steps old"
        name = "ground" if ground else f"uav{view.teammate}"
        label.text = f"{name}: {age}, next in <= {view.predicted_interval:g}"
        label.color.r = label.color.g = label.color.b = label.color.a = 1.0
        out.markers.append(arrow)
        out.markers.append(label)
    return out
