"""The in-process recording of a mission: the bag the ROS system records, without ROS.

:func:`record_mission` flies a mission with :class:`~uav_coop.sim.runner.LocalTeam`, as
``uavcoop run`` does, and writes every message the ROS nodes publish when a recorder is
attached (``run_mission.sh --record``) on the same topic, at the same simulated time, from
the same builders (:mod:`uav_coop.sim.wire`), encoded to CDR by ``mcap-ros2-support``:

- the world: per step each UAV's ``observation`` (the farewells
  too), ``clock``, each UAV's ``pose``, ``mission_status``, the moving ``world/markers``
  (all of them and ``link_stats`` every ``stats_every`` steps and at the end), each
  ``radio_in`` and ``ground/radio_in``; ``diagnostics`` at the end;
- each UAV: ``radio_out`` (``transit_out``), ``command``, and every ``publish_every`` steps
  its ``belief``, ``plan``, ``teammates`` and ``teammate_markers``; in a transit its
  ``reference_curve`` at take-off and with each plan it takes;
- the station: ``ground/radio_out``, and for a transit ``ground/reference_plan``, each
  ``uavN/reference_path`` and ``ground/pareto_front`` before take-off and with each replan.

Two bags of one mission, recorded either way, hold the same messages topic by topic
(:func:`uav_coop.bag.compare.differences`), but for what no two runs share: the
``auth_tag`` of every signed message (the in-process run has no key: zeros), every
``planning_ms`` (wall time) and the ``/diagnostics`` the world publishes about once a wall
second (only the last, at the end, is compared).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from uav_coop import protocol
from uav_coop.bag.rosbag2 import BagWriter, Qos
from uav_coop.model import Scenario
from uav_coop.protocol import QosSpec
from uav_coop.search.planners import Plan
from uav_coop.sim import wire
from uav_coop.sim.mission import Deliveries, Mission, StepStart
from uav_coop.sim.radio import GroundHeader, GroundReport, PlanUpdate, ReportHeader, TeamReport, TransitReport
from uav_coop.sim.results import MissionResult, planner_timing
from uav_coop.sim.runner import LocalTeam, Payload, fly
from uav_coop.sim.transit.planning import pareto_set

__all__ = ["ZERO_TAG", "MissionRecording", "record_mission"]

ZERO_TAG = bytes(protocol.AUTH_TAG_BYTES)
#: The ground node's default λ sweep for ``ground/pareto_front`` (its ``pareto_sweep``).
PARETO_SWEEP = 8
PUBLISH_EVERY = 10  # the UAV node's default ``publish_every``
STATS_EVERY = 10  # the world node's default ``stats_every``
WORLD_NODE = "world_sim"

_MSG = "uav_coop_msgs/msg/"
#: Each topic (relative) as its node publishes it: type and QoS (uav_coop.protocol's specs).
_WORLD_TOPICS: dict[str, tuple[str, QosSpec]] = {
    protocol.CLOCK_TOPIC: ("rosgraph_msgs/msg/Clock", protocol.CLOCK),
    protocol.MISSION_STATUS_TOPIC: (_MSG + "MissionStatus", protocol.LATCHED),
    protocol.LINK_STATS_TOPIC: (_MSG + "LinkStats", protocol.STATS),
    protocol.DIAGNOSTICS_TOPIC: ("diagnostic_msgs/msg/DiagnosticArray", protocol.NEWEST),
    protocol.TRUTH_MARKERS_TOPIC: ("visualization_msgs/msg/MarkerArray", protocol.LATCHED),
    protocol.GROUND_RADIO_IN_TOPIC: (_MSG + "RadioDelivery", protocol.LOCKSTEP),
    protocol.GROUND_RADIO_OUT_TOPIC: (_MSG + "GroundReport", protocol.LOCKSTEP),
    protocol.REFERENCE_PLAN_TOPIC: (_MSG + "ReferencePlan", protocol.LATCHED),
    protocol.PARETO_FRONT_TOPIC: (_MSG + "ParetoFront", protocol.LATCHED),
}
_UAV_TOPICS: dict[str, tuple[str, QosSpec]] = {
    "observation": (_MSG + "Observation", protocol.LOCKSTEP),
    "radio_in": (_MSG + "RadioDelivery", protocol.LOCKSTEP),
    "radio_out": (_MSG + "TeamMessage", protocol.LOCKSTEP),
    "transit_out": (_MSG + "TransitReport", protocol.LOCKSTEP),
    "command": (_MSG + "Command", protocol.LOCKSTEP),
    "pose": ("geometry_msgs/msg/PoseStamped", protocol.NEWEST),
    "belief": ("nav_msgs/msg/OccupancyGrid", protocol.LATCHED),
    "plan": ("nav_msgs/msg/Path", protocol.LATCHED),
    "teammates": (_MSG + "TeammateEstimate", protocol.STATS),
    "teammate_markers": ("visualization_msgs/msg/MarkerArray", protocol.LATCHED),
    "reference_curve": ("nav_msgs/msg/Path", protocol.LATCHED),
    "reference_path": ("nav_msgs/msg/Path", protocol.LATCHED),
}


def topic_spec(relative: str) -> tuple[str, QosSpec]:
    """The type and QoS its node publishes the (relative) topic with."""
    if relative in _WORLD_TOPICS:
        return _WORLD_TOPICS[relative]
    head, _, tail = relative.partition("/")
    if head.startswith("uav") and head[3:].isdigit() and tail in _UAV_TOPICS:
        return _UAV_TOPICS[tail]
    raise KeyError(f"{relative}: not a topic of the mission")


def _qos(spec: QosSpec) -> Qos:
    return Qos(spec.reliable, spec.transient_local, spec.depth, spec.liveliness_lease_s)


def _ns(at: wire.Msg) -> int:
    return int(at["sec"]) * 1_000_000_000 + int(at["nanosec"])


def _signed(msg: wire.Msg) -> wire.Msg:
    """A message the ROS nodes sign, with the tag of a mission without a key."""
    msg["auth_tag"] = ZERO_TAG
    return msg


def _kind_of(kinds: dict[int, str]) -> Callable[[Any], str]:
    return lambda msg: kinds[id(msg)]


class MissionRecording:
    """Writes what each node of the ROS system would publish, hearing the engine
    (``on_start``) and the team (:class:`~uav_coop.sim.runner.MissionTap`)."""

    def __init__(
        self,
        writer: BagWriter,
        mission: Mission[Payload],
        scenario: Scenario,
        *,
        step_period_s: float = 1.0,
        publish_every: int = PUBLISH_EVERY,
        stats_every: int = STATS_EVERY,
        pareto_sweep: int = PARETO_SWEEP,
        namespace: str = "/",
    ) -> None:
        self.writer, self.mission, self.scenario = writer, mission, scenario
        self.period, self.publish_every, self.stats_every = step_period_s, publish_every, stats_every
        self.pareto_sweep = pareto_sweep
        self.prefix = namespace.rstrip("/") + "/"
        self.team: LocalTeam | None = None
        self.obs_stamp: dict[int, wire.Msg] = {}
        # what each sender radioed, as its message, to put into the deliveries that carry it
        self.radioed_msgs: dict[tuple[str, int, int], wire.Msg] = {}
        self.revision: dict[int, int] = {}
        self.plan_packet: wire.Msg | None = None
        self.news_step: int | None = None  # the step whose deliveries carried the broadcast news

    # --- writing ---------------------------------------------------------------------------------
    def write(self, relative: str, at: wire.Msg, msg: wire.Msg) -> None:
        topic = self.prefix + relative
        if not self.writer.has_topic(topic):
            type_name, spec = topic_spec(relative)
            self.writer.add_topic(topic, type_name, [_qos(spec)])
        self.writer.write_dict(topic, _ns(at), msg)

    def at(self, step: int) -> wire.Msg:
        return wire.stamp(step, self.period)

    # --- before take-off ---------------------------------------------------------------------------
    def begin(self, team: LocalTeam) -> None:
        """What the nodes publish once they are up: for a transit the station's offline plan,
        its Pareto set and each UAV's reference curve (the world's heartbeat is not recorded:
        ``uav_coop_ros.topic_watch.NOT_WATCHED``)."""
        self.team = team
        m, at0 = self.mission, self.at(0)
        if self.scenario.transit is not None and m.offline is not None:
            plan = wire.reference_plan(m.offline, 0, at0)
            self.write(protocol.REFERENCE_PLAN_TOPIC, at0, _signed(plan))
            for i, path in enumerate(m.offline.paths):
                self.write(protocol.reference_path_topic(i), at0, wire.reference_path(path, at0))
            if self.pareto_sweep > 0:
                front, solved = pareto_set(self.scenario, self.pareto_sweep)
                self.write(protocol.PARETO_FRONT_TOPIC, at0, wire.pareto_front(front, solved, at0))
            for k, agent in enumerate(team.transit_agents):
                self.revision[k] = agent.revision
                self.write(protocol.reference_curve_topic(k), at0, wire.curve(agent.flyer.reference.points, at0))

    # --- the world's step ----------------------------------------------------------------------
    def on_start(self, start: StepStart) -> None:
        m = self.mission
        at = self.at(m.clock_step)
        for obs in (*start.farewells, *start.observations):
            self.write(protocol.observation_topic(obs.uav), at, _signed(wire.observation(obs, at)))
        self.write(protocol.CLOCK_TOPIC, at, wire.clock(at))
        for obs in start.observations:
            self.obs_stamp[obs.uav] = at
            self.write(protocol.pose_topic(obs.uav), at, wire.pose(obs, at))
        self.write(protocol.MISSION_STATUS_TOPIC, at, _signed(wire.mission_status(m, at)))
        if m.done:
            self._stats(at)
            self.write(protocol.DIAGNOSTICS_TOPIC, at, wire.diagnostics(m, WORLD_NODE, at))
        elif m.step > 0 and m.step % self.stats_every == 0:
            self._stats(at)
        else:
            self._markers(at, moving_only=True)

    def _stats(self, at: wire.Msg) -> None:
        m = self.mission
        for (s, r), counts in sorted(m.link_counts().items()):
            self.write(protocol.LINK_STATS_TOPIC, at, wire.link_stats(s, r, m.step, counts, at))
        self._markers(at, moving_only=False)

    def _markers(self, at: wire.Msg, moving_only: bool) -> None:
        m = self.mission
        if m.phase == "transit" and m.transit_world is not None:
            markers = wire.transit_markers(m.transit_world, at, moving_only)
        else:
            markers = wire.truth_markers(m.search_scenario, m.world, at, moving_only)
        self.write(protocol.TRUTH_MARKERS_TOPIC, at, markers)

    # --- the team (MissionTap) ---------------------------------------------------------------------
    def radioed(self, uav: int, payload: Payload) -> None:
        at = self.obs_stamp[uav]
        if isinstance(payload, TeamReport):
            msg = _signed(wire.team_message(payload, at))
            self.radioed_msgs[("team", uav, payload.seq)] = msg
            self.write(protocol.radio_out_topic(uav), at, msg)
        elif isinstance(payload, TransitReport):
            msg = _signed(wire.transit_report(payload, at))
            self.radioed_msgs[("transit", uav, payload.step)] = msg
            self.write(protocol.transit_out_topic(uav), at, msg)

    def _as_sent(self, header: Any) -> tuple[str, wire.Msg]:
        if isinstance(header, GroundHeader):
            key = ("ground", -1, header.seq)
        elif isinstance(header, ReportHeader):
            key = ("team", header.sender, header.seq)
        else:
            key = ("transit", header.sender, header.step)
        return key[0], self.radioed_msgs[key]

    def delivered(self, got: Deliveries[Payload]) -> None:
        m = self.mission
        at = self.at(m.clock_step)
        phase = wire.PHASE_TRANSIT if got.phase == "transit" else wire.PHASE_SEARCH
        news = None if got.news is None else wire.plan_packet(got.news, 0.0)
        self.news_step = got.step if got.news is not None else None
        receivers: list[tuple[int, str]] = [(uav, protocol.radio_in_topic(uav)) for uav in got.to_uav]
        if got.to_station is not None and m.ground_id is not None:
            receivers.append((m.ground_id, protocol.GROUND_RADIO_IN_TOPIC))
        for receiver, topic in receivers:
            sent = [self._as_sent(h) for h in got.headers.get(receiver, [])]
            kinds = {id(msg): kind for kind, msg in sent}
            to_station = receiver == m.ground_id
            delivery = wire.radio_delivery(
                got.step, receiver, [msg for _, msg in sent], _kind_of(kinds), at, phase, None if to_station else news
            )
            self.write(topic, at, _signed(delivery))

    def station_radioed(self, payload: Payload, header: GroundHeader) -> None:
        m = self.mission
        assert m.ground_id is not None and self.scenario.ground is not None
        at = self.at(header.step)  # the station stamps its report with the step it is for
        if isinstance(payload, GroundReport):
            relayed = tuple(self.radioed_msgs[("team", r.sender, r.seq)] for r in payload.relayed)
            as_sent: GroundReport[Any] = replace(payload, relayed=relayed)  # type: ignore[arg-type]
            msg = _signed(wire.ground_report(as_sent, at))
        else:
            cell = self.scenario.ground.cell
            msg = _signed(wire.transit_ground_report(m.ground_id, header.seq, header.step, cell, self.plan_packet, at))
        self.radioed_msgs[("ground", -1, header.seq)] = msg
        self.write(protocol.GROUND_RADIO_OUT_TOPIC, at, msg)

    def replanned(self, update: PlanUpdate, planning_ms: float) -> None:
        at = self.at(update.planned_step)
        self.plan_packet = wire.plan_packet(update, planning_ms)
        self.write(protocol.REFERENCE_PLAN_TOPIC, at, _signed(wire.plan_update(update, at, planning_ms)))
        for uav, path in update.paths.items():
            self.write(protocol.reference_path_topic(uav), at, wire.reference_path(path, at))

    def decided(self, uav: int, step: int, control: Plan | float) -> None:
        assert self.team is not None
        at = self.obs_stamp[uav]
        if isinstance(control, Plan):
            self.write(protocol.command_topic(uav), at, _signed(wire.command(control, step, at)))
            if self.publish_every and step % self.publish_every == 0:
                agent = self.team.agents[uav]
                self.write(protocol.belief_topic(uav), at, wire.belief(agent.belief, at))
                self.write(protocol.plan_topic(uav), at, wire.plan_path(control, at))
                views = agent.teammate_views()
                for view in views:
                    self.write(protocol.teammates_topic(uav), at, wire.teammate_estimate(view, uav, at))
                self.write(protocol.teammate_markers_topic(uav), at, wire.teammate_markers(views, uav, step, at))
            return
        transit = self.team.transit_agents[uav]
        # The UAV node republishes its curve with each broadcast it takes (a mission without a
        # station), and with each station plan that changed its revision.
        if self.news_step == step or transit.revision != self.revision.get(uav):
            self.revision[uav] = transit.revision
            self.write(protocol.reference_curve_topic(uav), at, wire.curve(transit.flyer.reference.points, at))
        command = wire.transit_command(uav, step, float(control), transit.revision, at)
        self.write(protocol.command_topic(uav), at, _signed(command))


def record_mission(
    scenario: Scenario,
    bag: str | Path,
    planner: str | None = None,
    planner_options: dict[str, Any] | None = None,
    custom_data: dict[str, str] | None = None,
) -> MissionResult:
    """Fly ``scenario`` in process (a search, or ingress then search, as ``uavcoop run``)
    and record it into the new bag folder ``bag``; the mission's result, equal to the
    unrecorded run's."""
    model = scenario.teammates
    mission: Mission[Payload] = Mission(scenario, planner=planner, teammates=model.policy)
    data = {"recorded_by": "uavcoop run", "namespace": "/", "scenario": scenario.name, "seed": str(scenario.seed)}
    data.update({"planner": mission.planner, "teammates": model.policy, **(custom_data or {})})
    writer = BagWriter(bag, data)
    try:
        recording = MissionRecording(writer, mission, scenario)
        team = LocalTeam(mission, planner_options=planner_options, teammates=model, tap=recording)
        recording.begin(team)
        result = fly(mission, team, on_start=recording.on_start).result()
    finally:
        writer.close()
    result.timing.update(planner_timing(team.plan_seconds, mission.n))
    return result
