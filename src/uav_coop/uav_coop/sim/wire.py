"""Every message the mission's nodes publish, as plain nested dicts in the ROS message's
layout (field names, 1-based cells, degrees, metres), built once from the core's objects.

Both transports use these builders: the ROS nodes' ``conversions.py`` fill their rclpy
messages from them (``uav_coop_ros.conversions.to_msg``), and the in-process recording
(:mod:`uav_coop.bag.record`) encodes them to CDR with ``mcap-ros2-support``. So a mission
recorded either way carries the same messages: one definition per message, no ROS import.

Conventions: ``stamp`` is a ``builtin_interfaces/Time`` as ``{"sec", "nanosec"}``
(:func:`stamp`); a field a builder leaves out keeps its message default (zeros, empty);
``auth_tag`` is never set here (the ROS nodes sign what they send, the in-process run has no
key). Cells in messages are the paper's 1-based coordinates; the map frame has 1 cell = 1 m
with cell (x, y) centred at (x, y).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from uav_coop import protocol
from uav_coop.model import Scenario
from uav_coop.planning.pareto import ParetoSolution
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan
from uav_coop.sim.agent import TeammateView
from uav_coop.sim.mission import STATION, TRANSIT, Mission, SearchObservation, TransitObservation
from uav_coop.sim.radio import GroundReport, PlanUpdate, TeamReport, Threat, TransitReport
from uav_coop.sim.relay import LinkCounts
from uav_coop.sim.transit.world import TransitWorld
from uav_coop.sim.world import World

Msg = dict[str, Any]

FRAME_ID = protocol.FRAME_ID
PHASE_SEARCH, PHASE_TRANSIT = 0, 1  # Observation.PHASE_*
NO_TARGET = -1  # Observation.NO_TARGET
STATE_RUNNING, STATE_DONE = 0, 1  # MissionStatus.STATE_*
# visualization_msgs/Marker types and action
ARROW, CUBE, SPHERE, CYLINDER, TEXT_VIEW_FACING, ADD = 0, 1, 2, 3, 9, 0
# diagnostic_msgs/DiagnosticStatus levels (a byte field: an int here, as CDR carries it)
OK, WARN, ERROR = 0, 1, 2
#: A link delivering less than this share of what it carried is reported as degraded.
DEGRADED_LINK = 0.5


def stamp(step: int, step_period_s: float) -> Msg:
    """Simulated time of step ``k`` (:func:`uav_coop.protocol.sim_time`)."""
    sec, nanosec = protocol.sim_time(step, step_period_s)
    return {"sec": sec, "nanosec": nanosec}


def header(at: Msg) -> Msg:
    return {"stamp": at, "frame_id": FRAME_ID}


def field_of(msg: Any, name: str) -> Any:
    """A field of a message given as a dict (in-process) or as an rclpy object (relayed as
    received)."""
    return msg[name] if isinstance(msg, dict) else getattr(msg, name)


# --- the world ---------------------------------------------------------------------------------
def clock(at: Msg) -> Msg:
    """rosgraph_msgs/Clock."""
    return {"clock": at}


def search_observation(obs: SearchObservation, at: Msg) -> Msg:
    """uav_coop_msgs/Observation of the search phase."""
    return {
        "header": header(at),
        "phase": PHASE_SEARCH,
        "step": obs.step,
        "uav_id": obs.uav,
        "cell_x": obs.cell[0] + 1,
        "cell_y": obs.cell[1] + 1,
        "heading_deg": obs.heading * 45,
        "found_target": NO_TARGET if obs.found_peak is None else obs.found_peak,
        "mission_over": obs.over,
    }


def transit_observation(obs: TransitObservation, at: Msg) -> Msg:
    """uav_coop_msgs/Observation of the transit: the continuous pose (1-based cells,
    radians), with the nearest cell and 45° heading for display, and the threat sensor's
    reading."""
    pose = obs.pose
    return {
        "header": header(at),
        "phase": PHASE_TRANSIT,
        "step": obs.step,
        "uav_id": obs.uav,
        "x": pose.x + 1.0,
        "y": pose.y + 1.0,
        "heading_rad": pose.theta,
        "cell_x": max(round(pose.x), 0) + 1,
        "cell_y": max(round(pose.y), 0) + 1,
        "heading_deg": (round(pose.theta / (math.pi / 4)) % 8) * 45,
        "found_target": NO_TARGET,
        "arrived": obs.arrived,
        "threat": [] if obs.threat is None else [threat(obs.threat)],
        "mission_over": obs.over,
    }


def observation(obs: SearchObservation | TransitObservation, at: Msg) -> Msg:
    if isinstance(obs, TransitObservation):
        return transit_observation(obs, at)
    return search_observation(obs, at)


def radio_delivery(
    step: int,
    receiver: int,
    messages: Sequence[Any],
    kind: Callable[[Any], str],
    at: Msg,
    phase: int = PHASE_SEARCH,
    news: Msg | Any | None = None,
) -> Msg:
    """uav_coop_msgs/RadioDelivery: what the relay delivered to ``receiver`` during ``step``,
    the senders' messages as they were radioed (``kind(m)``: "team", "ground" or "transit"),
    UAV reports and ground-station reports apart, each ordered by sent step, then sender
    (delayed messages from earlier steps first), and the transit's broadcast news (no
    station). The station's uplink is processed in the order heard (it replans on the first
    threat report), so transit reports keep the relay's order."""
    team = [m for m in messages if kind(m) == "team"]
    ground = [m for m in messages if kind(m) == "ground"]
    return {
        "header": header(at),
        "step": step,
        "receiver": receiver,
        "phase": phase,
        "transit_reports": [m for m in messages if kind(m) == "transit"],
        "messages": sorted(team, key=lambda m: (field_of(m, "step"), field_of(m, "sender"))),
        "ground_reports": sorted(ground, key=lambda m: (field_of(m, "step"), field_of(m, "seq"))),
        "news": [] if news is None else [news],
    }


def link_stats(sender: int, receiver: int, step: int, counts: LinkCounts, at: Msg) -> Msg:
    """uav_coop_msgs/LinkStats: one directed link's counts up to ``step``."""
    return {
        "header": header(at),
        "sender": sender,
        "receiver": receiver,
        "step": step,
        "sent": counts.sent,
        "delivered": counts.delivered,
        "dropped_range": counts.dropped["range"],
        "dropped_loss": counts.dropped["loss"],
        "dropped_bandwidth": counts.dropped["bandwidth"],
        "dropped_receiver_lost": counts.dropped["receiver_lost"],
        "in_flight": counts.in_flight,
    }


def mission_status(mission: Mission[Any], at: Msg) -> Msg:
    """uav_coop_msgs/MissionStatus: the phase's step, who is live or lost, targets and
    credits so far."""
    scenario, world = mission.scenario, mission.world
    return {
        "header": header(at),
        "scenario": scenario.name,
        "step": mission.step,
        "k_max": scenario.public.k_max,
        "state": STATE_DONE if mission.done else STATE_RUNNING,
        "targets_found": len(world.found_step),
        "targets_total": len(scenario.truth.targets),
        "credits": world.credits,
        "max_credits": sum(t.priority for t in scenario.truth.targets),
        "live_uavs": sorted(mission.live),
        "lost_uavs": sorted(mission.lost),
        "late_commands": mission.late_commands,
        "phase": PHASE_TRANSIT if mission.phase == TRANSIT else PHASE_SEARCH,
    }


def quaternion(yaw: float) -> Msg:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def cell_pose(cell: Cell, heading: int) -> Msg:
    """geometry_msgs/Pose of a 0-based cell and heading (45° units): the cell's centre
    (1-based coordinates, metres) and the heading as a yaw quaternion."""
    return {
        "position": {"x": float(cell[0] + 1), "y": float(cell[1] + 1), "z": 0.0},
        "orientation": quaternion(heading * math.pi / 4),
    }


def pose(obs: SearchObservation | TransitObservation, at: Msg) -> Msg:
    """geometry_msgs/PoseStamped of a UAV at the start of a step, in frame ``map`` (REP 103:
    metres, yaw counter-clockwise from +x)."""
    if isinstance(obs, TransitObservation):
        body = {
            "position": {"x": obs.pose.x + 1.0, "y": obs.pose.y + 1.0, "z": 0.0},
            "orientation": quaternion(obs.pose.theta),
        }
    else:
        body = cell_pose(obs.cell, obs.heading)
    return {"header": header(at), "pose": body}


def _key_values(values: dict[str, Any]) -> list[Msg]:
    return [{"key": k, "value": str(v)} for k, v in values.items()]


def _status(name: str, level: int, message: str, values: dict[str, Any]) -> Msg:
    return {"level": level, "name": name, "message": message, "hardware_id": "uav_coop", "values": _key_values(values)}


def diagnostics(mission: Mission[Any], node: str, at: Msg) -> Msg:
    """diagnostic_msgs/DiagnosticArray: the mission's health: the world (``node``), each UAV
    (deadlines missed in a row: WARN; lost: ERROR), the ground station, and each directed
    link that carried messages (delivery ratio below DEGRADED_LINK: WARN)."""
    live, lost = mission.live, mission.lost
    status = [
        _status(
            f"{node}: mission",
            OK if not lost else WARN,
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
    ]
    for uav in range(mission.n):
        missed = mission.missed_in_a_row(uav)
        if uav in lost:
            level, text = ERROR, f"lost: {mission.lost_why.get(f'UAV {uav}', 'taken out of the mission')}"
        elif missed:
            level, text = WARN, f"missed {missed} deadline(s) in a row (lost at {mission.max_missed})"
        else:
            level, text = OK, "answering every step"
        status.append(_status(f"{node}: uav{uav}", level, text, {"missed_in_a_row": missed}))
    if mission.ground_id is not None:
        status.append(
            _status(
                f"{node}: ground",
                ERROR if mission.station_lost else OK,
                f"lost: {mission.lost_why.get(STATION, 'taken out of the mission')}"
                if mission.station_lost
                else "answering every step",
                {"radio_id": mission.ground_id},
            )
        )
    for (sender, receiver), counts in sorted(mission.link_counts().items()):
        done = counts.delivered + sum(counts.dropped.values())
        if counts.sent == 0:
            continue
        ratio = counts.delivered / done if done else 1.0
        status.append(
            _status(
                f"{node}: link {sender}->{receiver}",
                WARN if done and ratio < DEGRADED_LINK else OK,
                f"delivered {ratio:.0%} of {done} settled messages",
                {"delivery_ratio": round(ratio, 3), **counts.to_dict()},
            )
        )
    return {"header": header(at), "status": status}


def _color(r: float, g: float, b: float, a: float = 1.0) -> Msg:
    return {"r": r, "g": g, "b": b, "a": a}


def _marker(at: Msg, ns: str, ident: int, kind: int, x: float, y: float, scale: float, color: Msg) -> Msg:
    return {
        "header": header(at),
        "ns": ns,
        "id": ident,
        "type": kind,
        "action": ADD,
        "pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "scale": {"x": scale, "y": scale, "z": scale},
        "color": color,
        "lifetime": {"sec": 0, "nanosec": 0},
    }


def transit_markers(world: TransitWorld, at: Msg, moving_only: bool = False) -> Msg:
    """visualization_msgs/MarkerArray, the transit's ground truth: each UAV as an arrow along
    its heading (grey once arrived), its ingress point, the known hostile areas (disks of
    their radius) and the pop-up threat once it has appeared (red). ``moving_only``: the UAVs
    alone (what changes every step)."""
    markers = []
    if not moving_only:
        for k, (c, _, r) in enumerate(world.spec.hostile):
            markers.append(
                _marker(at, "hostile", k, CYLINDER, c[0] + 1.0, c[1] + 1.0, 2 * r, _color(0.9, 0.4, 0.1, 0.3))
            )
        event = world.spec.popup
        if event is not None and world.popup_active:
            x, y = event.centre[0] + 1.0, event.centre[1] + 1.0
            markers.append(_marker(at, "popup", 0, CYLINDER, x, y, 2 * event.radius, _color(1.0, 0.0, 0.0, 0.5)))
        for k, goal in enumerate(world.goals):
            color = _color(0.1, 0.8, 0.1) if world.arrived[k] else _color(0.2, 0.4, 0.9)
            markers.append(_marker(at, "ingress_points", k, CUBE, goal[0] + 1.0, goal[1] + 1.0, 0.8, color))
    for k, p in enumerate(world.poses):
        color = _color(0.5, 0.5, 0.5) if world.arrived[k] else _color(1.0, 0.6, 0.0)
        m = _marker(at, "uavs", k, ARROW, p.x + 1.0, p.y + 1.0, 1.0, color)
        m["pose"]["orientation"] = quaternion(p.theta)
        m["scale"] = {"x": 1.0, "y": 0.3, "z": 0.3}
        markers.append(m)
    return {"markers": markers}


def truth_markers(scenario: Scenario, world: World, at: Msg, moving_only: bool = False) -> Msg:
    """visualization_msgs/MarkerArray, the search's ground truth: targets (green once
    found), prior peak centres, vehicles. ``moving_only``: the vehicles alone."""
    markers = []
    if not moving_only:
        for t in scenario.truth.targets:
            color = _color(0.1, 0.8, 0.1) if t.peak in world.found_step else _color(0.9, 0.1, 0.1)
            markers.append(_marker(at, "targets", t.peak, SPHERE, t.cell[0] + 1.0, t.cell[1] + 1.0, 1.2, color))
        for i, p in enumerate(scenario.public.peaks):
            markers.append(
                _marker(
                    at,
                    "prior_peaks",
                    i,
                    CYLINDER,
                    p.centre[0] + 1.0,
                    p.centre[1] + 1.0,
                    2 * p.width,
                    _color(0.2, 0.4, 0.9, 0.25),
                )
            )
    for vid, state in world.states.items():
        color = _color(0.5, 0.5, 0.5) if vid in world.lost else _color(1.0, 0.6, 0.0)
        markers.append(_marker(at, "uavs", vid, CUBE, state.cell[0] + 1.0, state.cell[1] + 1.0, 0.9, color))
    return {"markers": markers}


# --- a UAV -------------------------------------------------------------------------------------
def team_message(report: TeamReport, at: Msg) -> Msg:
    """uav_coop_msgs/TeamMessage: what a UAV radios at a search step."""
    msg: Msg = {
        "header": header(at),
        "sender": report.sender,
        "seq": report.seq,
        "step": report.step,
        "cell_x": report.cell[0] + 1,
        "cell_y": report.cell[1] + 1,
        "heading_deg": report.heading * 45,
        "sensed_x": [c[0] + 1 for c, _ in report.sensed],
        "sensed_y": [c[1] + 1 for c, _ in report.sensed],
        "sensed_target": [NO_TARGET if f is None else f for _, f in report.sensed],
        "plan_x": [c[0] + 1 for c in report.plan],
        "plan_y": [c[1] + 1 for c in report.plan],
    }
    if report.goal is not None:
        msg["goal_x"], msg["goal_y"] = report.goal[0] + 1, report.goal[1] + 1
    return msg


def command(plan: Plan, step: int, at: Msg) -> Msg:
    """uav_coop_msgs/Command of the search: the wanted heading and the plan's goal."""
    return {
        "header": header(at),
        "step": step,
        "uav_id": plan.vehicle_id,
        "wanted_heading_deg": plan.wanted_heading * 45,
        "goal_x": plan.goal[0] + 1,
        "goal_y": plan.goal[1] + 1,
        "behaviour": plan.behaviour,
    }


def transit_command(uav_id: int, step: int, turn: float, revision: int, at: Msg) -> Msg:
    """uav_coop_msgs/Command of the transit: the turn and the plan revision it follows."""
    return {
        "header": header(at),
        "phase": PHASE_TRANSIT,
        "step": step,
        "uav_id": uav_id,
        "turn_rad": float(turn),
        "plan_revision": revision,
        "behaviour": "foraging",
    }


def belief(belief: SearchBelief, at: Msg) -> Msg:
    """nav_msgs/OccupancyGrid of the UAV's surrogate map ``Mp(k)``: 0..100, scaled to the
    map's maximum (100 = the most likely cell); one cell per metre, origin (0.5, 0.5)."""
    mp = belief.prior()
    top = float(mp.max())
    scaled = np.zeros_like(mp) if top <= 0 else np.rint(100.0 * mp / top)
    return {
        "header": header(at),
        "info": {
            "map_load_time": at,
            "resolution": 1.0,
            "width": belief.width,
            "height": belief.height,
            "origin": {"position": {"x": 0.5, "y": 0.5, "z": 0.0}, "orientation": quaternion(0.0)},
        },
        # row-major with x fastest: data[y * width + x]; the core's arrays are [x, y]
        "data": scaled.T.astype(np.int8).ravel().tolist(),
    }


def plan_path(plan: Plan, at: Msg) -> Msg:
    """nav_msgs/Path of the planned trajectory through cell centres."""
    cells = (plan.start.cell, *plan.trajectory)
    headings = [plan.start.heading]
    for a, b in itertools.pairwise(cells):
        headings.append(round(math.atan2(b[1] - a[1], b[0] - a[0]) / (math.pi / 4)) % 8)
    poses = [{"header": header(at), "pose": cell_pose(c, h)} for c, h in zip(cells, headings, strict=True)]
    return {"header": header(at), "poses": poses}


def teammate_estimate(view: TeammateView, observer: int, at: Msg) -> Msg:
    """uav_coop_msgs/TeammateEstimate: what ``observer`` knows and predicts of a teammate."""
    r = view.reception
    return {
        "header": header(at),
        "observer": observer,
        "teammate": view.teammate,
        "policy": view.policy,
        "last_update_step": view.last_update_step,
        "last_report_step": view.last_report_step,
        "predicted_state": view.predicted_state,
        "predicted_interval": float(view.predicted_interval),
        "markov_order": view.markov_order,
        "state_probabilities": [float(p) for p in view.state_probabilities],
        "cell_x": view.planned.cell[0] + 1,
        "cell_y": view.planned.cell[1] + 1,
        "heading_deg": view.planned.heading * 45,
        "received": r.received,
        "gaps": r.gaps,
        "duplicates": r.duplicates,
        "reordered": r.reordered,
    }


def teammate_markers(views: Sequence[TeammateView], observer: int, step: int, at: Msg) -> Msg:
    """visualization_msgs/MarkerArray: an arrow per teammate at the pose this UAV plans it
    at, and a label with how old its news is; namespace ``uav<observer>/teammates``. The
    ground station's link (``policy == "ground"``) is a cube at the station."""
    markers = []
    for view in views:
        ground = view.policy == "ground"
        stale = view.last_report_step < step
        body = cell_pose(view.planned.cell, view.planned.heading)
        size = (1.5, 1.5, 1.5) if ground else (2.0, 0.4, 0.4)
        r, g, b, a = (1.0, 0.5, 0.0, 0.9) if stale else (0.0, 0.6, 1.0, 0.9)
        ns = f"uav{observer}/teammates"
        markers.append(
            {
                "header": header(at),
                "ns": ns,
                "id": 2 * view.teammate,
                "type": CUBE if ground else ARROW,
                "action": ADD,
                "pose": body,
                "scale": {"x": size[0], "y": size[1], "z": size[2]},
                "color": _color(r, g, b, a),
            }
        )
        age = "never heard" if view.last_report_step < 0 else f"{step - view.last_report_step} steps old"
        name = "ground" if ground else f"uav{view.teammate}"
        position = body["position"]
        markers.append(
            {
                "header": header(at),
                "ns": ns,
                "id": 2 * view.teammate + 1,
                "type": TEXT_VIEW_FACING,
                "action": ADD,
                "pose": {
                    "position": {"x": position["x"], "y": position["y"] + 1.5, "z": 1.0},
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                },
                "scale": {"x": 0.0, "y": 0.0, "z": 1.2},
                "text": f"{name}: {age}, next in <= {view.predicted_interval:g}",
                "color": _color(1.0, 1.0, 1.0, 1.0),
            }
        )
    return {"markers": markers}


def threat(t: Threat) -> Msg:
    """uav_coop_msgs/Threat (centre in 1-based cells)."""
    return {
        "centre_x": float(t.centre[0]) + 1.0,
        "centre_y": float(t.centre[1]) + 1.0,
        "intensity": float(t.intensity),
        "radius": float(t.radius),
    }


def transit_report(report: TransitReport, at: Msg) -> Msg:
    """uav_coop_msgs/TransitReport: what a UAV radios every transit step (seq = step)."""
    return {
        "header": header(at),
        "sender": report.sender,
        "seq": report.step,
        "step": report.step,
        "x": report.pose.x + 1.0,
        "y": report.pose.y + 1.0,
        "heading_rad": report.pose.theta,
        "arrived": report.arrived,
        "threat": [] if report.threat is None else [threat(report.threat)],
    }


def curve(points: np.ndarray, at: Msg) -> Msg:
    """nav_msgs/Path of the curve a UAV flies (points in 0-based cells, shape (n, 2)), each
    pose facing the next point."""
    yaw = 0.0
    poses = []
    for k, (x, y) in enumerate(points):
        if k + 1 < len(points) and (points[k + 1][0] != x or points[k + 1][1] != y):
            yaw = math.atan2(points[k + 1][1] - y, points[k + 1][0] - x)
        position = {"x": float(x) + 1.0, "y": float(y) + 1.0, "z": 0.0}
        poses.append({"header": header(at), "pose": {"position": position, "orientation": quaternion(yaw)}})
    return {"header": header(at), "poses": poses}


# --- the ground station ----------------------------------------------------------------------
def ground_report(report: GroundReport[Any], at: Msg) -> Msg:
    """uav_coop_msgs/GroundReport of the search: the station repeats the UAV reports it heard
    as they arrived (``relayed``: messages as received, never converted)."""
    return {
        "header": header(at),
        "sender": report.sender,
        "seq": report.seq,
        "step": report.step,
        "cell_x": report.cell[0] + 1,
        "cell_y": report.cell[1] + 1,
        "relayed": list(report.relayed),
    }


def transit_ground_report(sender: int, seq: int, step: int, cell: Cell, plan: Msg | Any | None, at: Msg) -> Msg:
    """uav_coop_msgs/GroundReport of the transit: the station's packet for ``step`` with its
    current plan (a PlanPacket), if it has one."""
    return {
        "header": header(at),
        "phase": PHASE_TRANSIT,
        "sender": sender,
        "seq": seq,
        "step": step,
        "cell_x": cell[0] + 1,
        "cell_y": cell[1] + 1,
        "plan": [] if plan is None else [plan],
    }


def plan_packet(update: PlanUpdate, planning_ms: float) -> Msg:
    """uav_coop_msgs/PlanPacket: the replan as the station radios it, cell lists in UAV
    order, 1-based."""
    ids = sorted(update.paths)
    ends, xs, ys = [], [], []
    for uav in ids:
        for x, y in update.paths[uav]:
            xs.append(x + 1)
            ys.append(y + 1)
        ends.append(len(xs))
    return {
        "revision": update.revision,
        "planned_step": update.planned_step,
        "planning_ms": float(planning_ms),
        "uav_ids": ids,
        "path_ends": ends,
        "cells_x": xs,
        "cells_y": ys,
        "threats": [threat(t) for t in update.threats],
    }


def reference_path(cells: Sequence[tuple[int, int]], at: Msg) -> Msg:
    """nav_msgs/Path of a reference path through cell centres (0-based cells in)."""
    return curve(np.asarray(cells, dtype=float).reshape(-1, 2), at)


def reference_plan(
    solution: ParetoSolution,
    revision: int,
    at: Msg,
    uav_ids: Sequence[int] | None = None,
    threats: Sequence[Threat] = (),
    planned_step: int = 0,
    planning_ms: float = 0.0,
) -> Msg:
    """uav_coop_msgs/ReferencePlan of ``uav_ids`` (all UAVs, in order, if ``None``)."""
    return {
        "header": header(at),
        "revision": revision,
        "lambdas": [float(v) for v in solution.lambdas],
        "objectives": [float(v) for v in solution.objectives],
        "survival": [float(v) for v in solution.survival],
        "potential": float(solution.potential),
        "paths": [reference_path(p, at) for p in solution.paths],
        "threats": [threat(t) for t in threats],
        "planned_step": planned_step,
        "planning_ms": float(planning_ms),
        "uav_ids": list(range(len(solution.paths)) if uav_ids is None else uav_ids),
    }


def plan_update(update: PlanUpdate, at: Msg, planning_ms: float) -> Msg:
    """The station's replan as a ReferencePlan (the UAVs still flying, in id order)."""
    assert update.solution is not None
    return reference_plan(
        update.solution, update.revision, at, sorted(update.paths), update.threats, update.planned_step, planning_ms
    )


def pareto_front(front: Sequence[ParetoSolution], sweep_size: int, at: Msg) -> Msg:
    """uav_coop_msgs/ParetoFront: the λ sweep's non-dominated plans."""
    return {
        "header": header(at),
        "sweep_size": sweep_size,
        "solutions": [reference_plan(s, 0, at) for s in front],
    }
