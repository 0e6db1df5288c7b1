"""The world node: the mission engine (:class:`uav_coop.sim.mission.Mission`) on ROS topics.

It declares the parameters, creates the endpoints, converts messages and keeps the wall-clock
deadlines; the engine decides everything else (the truth, both phases, the relay, the
station, who is lost, the result). The step cycle is in :mod:`uav_coop.protocol`. Driven by
callbacks and one short timer that checks deadlines: nothing blocks.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from enum import Enum
from functools import partial
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock as RclpyClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from ground_planner.conversions import plan_update_to_packet
from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.outputs import OutputError
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.sim.mission import SEARCH, TRANSIT, Mission, Stage, StepStart
from uav_coop.sim.results import MissionResult
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    LinkStats,
    MissionStatus,
    Observation,
    RadioDelivery,
    TeamMessage,
    TransitReport,
)
from uav_coop_ros import splice
from uav_coop_ros.auth import GROUND_ROLE, STATUS_ROLE, Keyring, uav_role
from uav_coop_ros.node_tools import (
    Param,
    declare,
    lockstep_publisher,
    lockstep_subscription,
    qos_profile,
    refuse_renamed,
    run_node,
    sim_time,
)
from uav_coop_ros.refusals import Refusals
from world_sim import conversions as conv

PHASE_CODE = {TRANSIT: Observation.PHASE_TRANSIT, SEARCH: Observation.PHASE_SEARCH}
PHASE_NAME = {code: name for name, code in PHASE_CODE.items()}


class Wait(Enum):
    """What the deadline timer waits for (the engine's stage says the rest)."""

    CONNECT = "waiting for UAVs"
    PACE = "pacing to pace_s"
    STEP = "in a step"
    DONE = "done"


PARAMETERS = (
    Param("scenario", "default", "scenario file (YAML) or built-in name"),
    Param("seed", -1, "seed of the channel models and the truth's draws; -1: the scenario's", -1, 2**31 - 1),
    Param("planner", "", "the UAVs' planner, recorded in results.json; empty: the scenario's"),
    Param("teammates", "", "the UAVs' teammate policy (naive, olfo), recorded in results.json; empty: the scenario's"),
    Param("out_dir", "", "folder for results.json at the end; empty: write nothing"),
    Param("step_deadline_s", 2.0, "wall seconds to wait for each phase of a step for late UAVs", 0.01, 3600.0),
    Param("max_missed", 3, "deadlines a UAV (or the station) may miss in a row before it is lost", 1, 1000),
    Param(
        "startup_timeout_s", 60.0, "wall seconds to wait for every UAV to connect before the first step", 0.1, 3600.0
    ),
    Param("step_period_s", 1.0, "simulated seconds per step (/clock)", 1e-6, 3600.0),
    Param(
        "stats_every", 10, "publish per-link stats and ground-truth markers every N steps (and at the end)", 1, 10**5
    ),
    Param("pace_s", 0.0, "least wall seconds per step, to watch a mission live; 0: as fast as it goes", 0.0, 3600.0),
    Param("key_file", "", "the mission's key file (64 hex digits, readable by its owner only); empty: no tags"),
    Param("recorded", False, "the mission is recorded: start only once the recorder hears every writer too"),
    Param("stay_up", False, "keep the node (and its latched topics) up after the mission ends"),
)


@dataclass(frozen=True)
class Radioed:
    """A UAV's TeamMessage as the engine relays it: the message (what tags and checks read)
    and its serialized bytes (what the deliveries carry)."""

    msg: TeamMessage
    raw: bytes


def delivery_out(
    keys: Keyring, role: str, step: int, receiver: int, payloads: list[Any], stamp: Any, phase: int, news: Any
) -> RadioDelivery | bytes:
    """What the world publishes for one receiver: its RadioDelivery signed for ``role``'s
    link, as bytes with the UAVs' TeamMessages spliced in as they came (``Radioed``), or the
    message itself when it carries none (the transit, an empty step)."""
    raw = {id(p.msg): p.raw for p in payloads if isinstance(p, Radioed)}
    messages = [p.msg if isinstance(p, Radioed) else p for p in payloads]
    delivery = keys.sign(conv.radio_delivery_to_msg(step, receiver, messages, stamp, phase, news), role)
    if not raw:
        return delivery
    return splice.delivery_bytes(delivery, [raw[id(m)] for m in delivery.messages])


class WorldNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("world_sim", **kwargs)
        v = declare(self, PARAMETERS)
        refuse_renamed(self, {"algorithm": "planner"})
        scenario = load_scenario(v["scenario"])
        scenario = replace(scenario, seed=v["seed"]) if v["seed"] >= 0 else scenario
        self.mission: Mission[Any] = Mission(
            scenario,
            planner=v["planner"] or None,
            teammates=v["teammates"] or None,
            max_missed=v["max_missed"],
        )
        self.out_dir = Path(v["out_dir"]) if v["out_dir"] else None
        # rclpy has checked each value's type and range (PARAMETERS)
        self.deadline_s, self.startup_timeout_s = v["step_deadline_s"], v["startup_timeout_s"]
        self.step_period, self.stats_every = v["step_period_s"], v["stats_every"]
        self.pace_s, self.stay_up = v["pace_s"], v["stay_up"]
        self.recorded = v["recorded"]
        self.scenario = scenario
        self.n = n = self.mission.n
        self.grid = (scenario.public.width, scenario.public.height)
        self.refusals = Refusals(self.get_logger())  # the counts that matter are the engine's
        self.bounds = agent_conv.Bounds.of(scenario)
        self.keys = Keyring.from_parameter(v["key_file"])

        latched, pub = qos_profile(protocol.LATCHED), self.create_publisher
        self.observation_pubs = [lockstep_publisher(self, Observation, protocol.observation_topic(i)) for i in range(n)]
        self.radio_in_pubs = [lockstep_publisher(self, RadioDelivery, protocol.radio_in_topic(i)) for i in range(n)]
        # Each UAV's topics speak for that UAV only: a message is bound to the topic it came on,
        # so one claiming another UAV's id is refused by the engine (its sender check).
        for i in range(n):
            # Raw: the world relays each report's bytes as they came (uav_coop_ros.splice)
            lockstep_subscription(self, TeamMessage, protocol.radio_out_topic(i), partial(self._on_radio, i), raw=True)
            lockstep_subscription(self, Command, protocol.command_topic(i), partial(self._on_command, i))
            if self.mission.transit_world is not None:
                topic = protocol.transit_out_topic(i)
                lockstep_subscription(self, TransitReport, topic, partial(self._on_transit_radio, i))
        self.station = self.mission.ground_id is not None
        if self.station:
            self.ground_in_pub = lockstep_publisher(self, RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC)
            lockstep_subscription(self, GroundReport, protocol.GROUND_RADIO_OUT_TOPIC, self._on_ground_radio)
        self.clock_pub = pub(Clock, protocol.CLOCK_TOPIC, qos_profile(protocol.CLOCK))
        self.status_pub = pub(MissionStatus, protocol.MISSION_STATUS_TOPIC, latched)
        # The heartbeat the UAVs and the station watch (liveliness, not data): one status now.
        self.alive_pub = pub(MissionStatus, protocol.WORLD_ALIVE_TOPIC, qos_profile(protocol.WORLD_ALIVE))
        self.link_pub = pub(LinkStats, protocol.LINK_STATS_TOPIC, qos_profile(protocol.STATS))
        self.pose_pubs = [pub(PoseStamped, protocol.pose_topic(i), qos_profile(protocol.NEWEST)) for i in range(n)]
        self.diagnostics_pub = pub(DiagnosticArray, protocol.DIAGNOSTICS_TOPIC, qos_profile(protocol.NEWEST))
        self.marker_pub = pub(MarkerArray, protocol.TRUTH_MARKERS_TOPIC, latched)
        self.world_writers = [p for p in self.publishers if not p.topic_name.endswith("/parameter_events")]

        self.wait = Wait.CONNECT
        self.deadline = time.monotonic() + self.startup_timeout_s
        self.step_started = 0.0
        self.result: MissionResult | None = None
        self.done = False
        self.alive_pub.publish(self.keys.sign(conv.mission_status_to_msg(self.mission, self._stamp()), STATUS_ROLE))
        # Deadlines, pacing and start-up are wall time: on the node's clock, with use_sim_time,
        # the tick would wait for the /clock that only the next step publishes.
        steady = RclpyClock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(0.01, self._tick, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.get_logger().info(f"world ready: scenario {scenario.name}, {n} UAVs, waiting for them")

    # --- connections and deadlines -------------------------------------------------------------
    def _recorder_hears_all(self) -> bool:
        """A recorded mission starts only once the recorder hears each of the world's writers
        (the lock-step ones have their node's reader too), so the bag has every message."""
        lockstep = {id(p) for p in (*self.observation_pubs, *self.radio_in_pubs)}
        if self.station:
            lockstep.add(id(self.ground_in_pub))
        return all(p.get_subscription_count() >= (2 if id(p) in lockstep else 1) for p in self.world_writers)

    def _connected(self, i: int) -> bool:
        need = 2 if self.recorded else 1  # the UAV's reader, and the recorder's
        return (
            self.observation_pubs[i].get_subscription_count() >= need
            and self.radio_in_pubs[i].get_subscription_count() >= need
            and self.count_publishers(protocol.command_topic(i)) > 0
            and self.count_publishers(protocol.radio_out_topic(i)) > 0
            and (self.mission.transit_world is None or self.count_publishers(protocol.transit_out_topic(i)) > 0)
        )

    def _station_connected(self) -> bool:
        return (
            self.ground_in_pub.get_subscription_count() >= (2 if self.recorded else 1)
            and self.count_publishers(protocol.GROUND_RADIO_OUT_TOPIC) > 0
        )

    def _tick(self) -> None:
        now, m = time.monotonic(), self.mission
        if self.wait is Wait.CONNECT:
            ready = [i for i in range(self.n) if self._connected(i)]
            station_ready = not self.station or self._station_connected()
            if self.recorded and not self._recorder_hears_all() and now <= self.deadline:
                return
            if (len(ready) == self.n and station_ready) or now > self.deadline:
                for i in sorted(set(range(self.n)) - set(ready)):
                    self.get_logger().warning(f"UAV {i} did not connect within {self.startup_timeout_s} s: lost")
                    m.mark_lost(i)
                if not station_ready:
                    self.get_logger().warning(
                        f"the ground station did not connect within {self.startup_timeout_s} s: lost"
                    )
                    m.mark_station_lost()
                station = "" if not self.station else f" and the ground station{'' if station_ready else ' not'}"
                self.get_logger().info(f"{len(ready)} of {self.n} UAVs{station} connected; starting")
                self._begin_step()
        elif self.wait is Wait.PACE and now >= self.deadline:
            self._begin_step()
        elif self.wait is Wait.STEP and now > self.deadline:
            if m.stage is Stage.RADIO:
                self._relay()
            elif m.stage is Stage.COMMAND:
                self._advance()

    # --- the step cycle ----------------------------------------------------------------------------
    def _stamp(self) -> Any:
        return sim_time(self.mission.clock_step, self.step_period)

    def _begin_step(self) -> None:
        m = self.mission
        phase_before = m.phase
        self.step_started = time.monotonic()
        start: StepStart = m.begin_step()
        stamp = self._stamp()
        # The observations first: they start the UAVs' work; the bookkeeping below overlaps it.
        for obs in (*start.farewells, *start.observations):
            self.observation_pubs[obs.uav].publish(
                self.keys.sign(conv.observation_to_msg(obs, stamp), uav_role(obs.uav))
            )
        self.clock_pub.publish(Clock(clock=stamp))
        for obs in start.observations:
            pose_pub = self.pose_pubs[obs.uav]
            if pose_pub.get_subscription_count() > 0:  # nobody listening: no cost on the step
                pose_pub.publish(conv.pose_to_msg(obs, stamp))
        if phase_before != m.phase and m.transit_record is not None:
            for obs in start.farewells:
                self.get_logger().warning(f"UAV {obs.uav} did not reach its ingress point: out of the mission")
            self.get_logger().info(f"{m.transit_result().summary()}; search begins")
        self.status_pub.publish(self.keys.sign(conv.mission_status_to_msg(m, stamp), STATUS_ROLE))
        if m.done:
            self._finish()
            return
        self.wait = Wait.STEP
        self.deadline = time.monotonic() + self.deadline_s
        if m.step > 0 and m.step % self.stats_every == 0:
            self._publish_stats(stamp)
        elif self.marker_pub.get_subscription_count() > 0:
            # A viewer or a recorder: the moving UAVs every step (all markers every stats_every).
            self._publish_markers(stamp, moving_only=True)

    def _authentic(self, msg: Any, role: str, what: str, topic: str) -> bool:
        """Whether ``msg`` carries its link's tag; if not, it is refused and counted."""
        if self.keys.verify(msg, role):
            return True
        self.mission.refuse(what, "not authenticated")
        self.refusals.refuse(topic, f"auth_tag: not this mission's {role}")
        return False

    def _on_radio(self, uav: int, raw: bytes) -> None:
        try:
            msg = splice.deserialize(raw, TeamMessage)
        except ValueError as exc:
            self.mission.refuse("radio", "malformed")
            self.refusals.refuse(protocol.radio_out_topic(uav), exc)
            return
        if not self._authentic(msg, uav_role(uav), "radio", protocol.radio_out_topic(uav)):
            return
        try:
            # Every field as a UAV reads it: the world relays only messages a UAV can take.
            agent_conv.report_from_msg(msg, self.bounds)
            header = conv.report_header_from_msg(msg, *self.grid)
        except ValueError as exc:
            self.mission.refuse("radio", "malformed")
            self.refusals.refuse(protocol.radio_out_topic(uav), exc)
            return
        self.mission.offer_radio(uav, Radioed(msg, splice.team_message_payload(raw, msg)), header)
        self._relay_if_complete()

    def _on_transit_radio(self, uav: int, msg: TransitReport) -> None:
        if not self._authentic(msg, uav_role(uav), "radio", protocol.transit_out_topic(uav)):
            return
        try:
            header = conv.transit_header_from_msg(msg, *self.grid)
        except ValueError as exc:
            self.mission.refuse("radio", "malformed")
            self.refusals.refuse(protocol.transit_out_topic(uav), exc)
            return
        self.mission.offer_radio(uav, msg, header)
        self._relay_if_complete()

    def _on_ground_radio(self, msg: GroundReport) -> None:
        if not self._authentic(msg, GROUND_ROLE, "radio", protocol.GROUND_RADIO_OUT_TOPIC):
            return
        try:
            agent_conv.ground_report_from_msg(msg, self.bounds)
            for plan in msg.plan:
                agent_conv.plan_update_from_packet(plan, self.bounds)
            header = conv.ground_header_from_msg(msg, *self.grid)
        except ValueError as exc:
            self.refusals.refuse(protocol.GROUND_RADIO_OUT_TOPIC, exc)
            return
        if int(msg.sender) != self.mission.ground_id:
            return
        self.mission.offer_ground(msg, header, PHASE_NAME.get(int(msg.phase)))
        self._relay_if_complete()

    def _relay_if_complete(self) -> None:
        if self.wait is Wait.STEP and self.mission.radio_complete:
            self._relay()

    def _relay(self) -> None:
        got = self.mission.relay()
        stamp = self._stamp()
        phase = PHASE_CODE[got.phase]
        news = None if got.news is None else plan_update_to_packet(got.news, 0.0)
        with self.keys.nested_once():  # each report goes into many deliveries: encode it once
            for uav, payloads in got.to_uav.items():  # one per live UAV, even an empty one: it closes the step
                self._deliver(self.radio_in_pubs[uav], uav_role(uav), got.step, uav, payloads, stamp, phase, news)
            if got.to_station is not None and self.mission.ground_id is not None:
                station = self.mission.ground_id
                self._deliver(self.ground_in_pub, GROUND_ROLE, got.step, station, got.to_station, stamp, phase, None)
        self.deadline = time.monotonic() + self.deadline_s

    def _deliver(
        self, pub: Any, role: str, step: int, receiver: int, payloads: list[Any], stamp: Any, phase: int, news: Any
    ) -> None:
        pub.publish(delivery_out(self.keys, role, step, receiver, payloads, stamp, phase, news))

    def _on_command(self, topic_uav: int, msg: Command) -> None:
        if not self._authentic(msg, uav_role(topic_uav), "command", protocol.command_topic(topic_uav)):
            return
        try:
            step, uav, control, revision, phase = conv.command_from_msg(msg)
        except ValueError as exc:
            self.mission.refuse("command", "malformed")
            self.refusals.refuse(protocol.command_topic(topic_uav), exc)
            return
        if uav != topic_uav:
            self.mission.refuse("command", "on another UAV's topic")
            return
        self.mission.command(uav, step, control, revision, phase)
        if self.wait is Wait.STEP and self.mission.commands_complete:
            self._advance()

    def _advance(self) -> None:
        m = self.mission
        lost_before = m.lost
        m.advance()
        for uav in sorted(m.lost - lost_before):
            self.get_logger().warning(f"UAV {uav} missed {m.max_missed} deadlines in a row: marked lost")
        if self.pace_s > 0:  # the timer starts the next step when its time has come
            self.wait = Wait.PACE
            self.deadline = self.step_started + self.pace_s
        else:
            self._begin_step()

    # --- what it shows and leaves ------------------------------------------------------------------
    def _publish_stats(self, stamp: Any) -> None:
        m = self.mission
        for (s, r), counts in sorted(m.link_counts().items()):
            self.link_pub.publish(conv.link_stats_to_msg(s, r, m.step, counts, stamp))
        self._publish_markers(stamp)

    def _publish_markers(self, stamp: Any, moving_only: bool = False) -> None:
        m = self.mission
        if m.phase == TRANSIT and m.transit_world is not None:
            self.marker_pub.publish(conv.transit_markers(m.transit_world, stamp, moving_only))
        else:
            self.marker_pub.publish(conv.truth_markers(m.search_scenario, m.world, stamp, moving_only))

    def _publish_diagnostics(self) -> None:
        if self.wait is not Wait.CONNECT:
            self.diagnostics_pub.publish(conv.diagnostics_to_msg(self.mission, self.get_name(), self._stamp()))

    def _finish(self) -> None:
        m = self.mission
        self.wait = Wait.DONE
        self._publish_stats(self._stamp())
        self._publish_diagnostics()
        result = m.result()
        self.result = result
        if self.out_dir is not None:
            try:
                result.write(self.out_dir / "results.json")
            except OutputError as exc:  # a full disk: the mission is lost, but said so, and no half file
                self.get_logger().error(f"could not write the mission's results: {exc}")
        self.get_logger().info(
            f"mission over at step {m.world.step}: {len(m.world.found_step)}/{len(self.scenario.truth.targets)}"
            f" targets, credits {m.world.credits}, lost UAVs {sorted(m.lost) or 'none'}"
        )
        self.done = not self.stay_up

    def leave_partial(self) -> None:
        """Stopped before the end (Ctrl-C, SIGTERM, ``--timeout``): a mission that had begun
        leaves what it had, as ``results.json`` flagged ``partial`` (why, the phase, the step).
        The driver (``run_mission.sh``) files it apart from any complete result."""
        if self.out_dir is None or self.wait in (Wait.CONNECT, Wait.DONE):
            return
        m = self.mission
        result = m.partial_result("stopped before its end (a signal or a shutdown)")
        try:
            result.write(self.out_dir / "results.json")
        except OutputError as exc:
            self.get_logger().error(f"could not write the partial results: {exc}")
            return
        self.get_logger().warning(
            f"stopped in the {m.phase} phase at step {m.step}: partial results in {self.out_dir / 'results.json'}"
        )


def main(args: list[str] | None = None) -> int:
    return run_node(
        "world_sim",
        WorldNode,
        lambda node: node.done,
        (ScenarioError, ValueError),
        args,
        on_stop=lambda node: node.leave_partial(),
    )


if __name__ == "__main__":
    sys.exit(main())
