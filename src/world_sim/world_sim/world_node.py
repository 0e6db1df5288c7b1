"""The world node: the mission engine (:class:`uav_coop.sim.mission.Mission`) on ROS topics.

It declares the parameters, creates the endpoints, converts messages and keeps the wall-clock
deadlines; the engine decides everything else (the truth, both phases, the relay, the
station, who is lost, the result). The step cycle is in :mod:`uav_coop.protocol`. Driven by
callbacks and one short timer that checks deadlines: nothing blocks.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

from rclpy.clock import Clock as RclpyClock
from rclpy.clock import ClockType
from rclpy.node import Node

from ground_planner.conversions import plan_update_to_packet
from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.outputs import OutputError
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.sim.mission import SEARCH, TRANSIT, Mission
from uav_coop.sim.nodes.world import Relayed, Wait, WorldEffects, WorldProtocol, WorldTiming
from uav_coop.sim.results import MissionResult
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    Observation,
    RadioDelivery,
    TeamMessage,
    TransitReport,
)
from uav_coop_ros import splice
from uav_coop_ros.auth import GROUND_ROLE, Keyring, uav_role
from uav_coop_ros.chaos import CallbackChaos
from uav_coop_ros.node_tools import (
    declare,
    lockstep_publisher,
    lockstep_subscription,
    refuse_renamed,
    run_node,
    sim_time,
)
from uav_coop_ros.refusals import Refusals
from world_sim import conversions as conv
from world_sim import graph
from world_sim.conversions import Radioed, delivery_out
from world_sim.display import WorldDisplay
from world_sim.join import TeamJoin
from world_sim.parameters import PARAMETERS

PHASE_CODE = {TRANSIT: Observation.PHASE_TRANSIT, SEARCH: Observation.PHASE_SEARCH}
PHASE_NAME = {code: name for name, code in PHASE_CODE.items()}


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
        # rclpy has checked each value's type and range (PARAMETERS)
        timing = WorldTiming(v["step_deadline_s"], v["startup_timeout_s"], v["pace_s"])
        self.proto: WorldProtocol[Any] = WorldProtocol(self.mission, timing, time.monotonic())
        self.out_dir = Path(v["out_dir"]) if v["out_dir"] else None
        self.step_period, self.stats_every, self.stay_up = v["step_period_s"], v["stats_every"], v["stay_up"]
        self.recorded = v["recorded"]
        self.scenario = scenario
        self.n = n = self.mission.n
        self.grid = (scenario.public.width, scenario.public.height)
        self.refusals = Refusals(self.get_logger())  # the counts that matter are the engine's
        self.bounds = agent_conv.Bounds.of(scenario)
        self.keys = Keyring.from_parameter(v["key_file"], self.get_namespace())
        self.chaos = CallbackChaos(self)
        later = self.chaos.later

        self.observation_pubs = [lockstep_publisher(self, Observation, protocol.observation_topic(i)) for i in range(n)]
        self.radio_in_pubs = [lockstep_publisher(self, RadioDelivery, protocol.radio_in_topic(i)) for i in range(n)]
        # Each UAV's topics speak for that UAV only: a message is bound to the topic it came on,
        # so one claiming another UAV's id is refused by the engine (its sender check).
        for i in range(n):
            # Raw: the world relays each report's bytes as they came (uav_coop_ros.splice)
            topic = protocol.radio_out_topic(i)
            lockstep_subscription(self, TeamMessage, topic, later(partial(self._on_radio, i)), raw=True)
            lockstep_subscription(
                self, Command, protocol.command_topic(i), later(partial(self._on_command, i)), raw=True
            )
            if self.mission.transit_world is not None:
                topic = protocol.transit_out_topic(i)
                lockstep_subscription(self, TransitReport, topic, later(partial(self._on_transit_radio, i)))
        self.station = self.mission.ground_id is not None
        if self.station:
            self.ground_in_pub = lockstep_publisher(self, RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC)
            topic = protocol.GROUND_RADIO_OUT_TOPIC
            lockstep_subscription(self, GroundReport, topic, later(self._on_ground_radio))
        self.display = WorldDisplay(self, self.mission, self.keys, self.stats_every)
        # What a recorder must hear before the start: the mission's writers, not the heartbeat.
        unrecorded = ("/parameter_events", "/" + protocol.WORLD_ALIVE_TOPIC)
        self.world_writers = [p for p in self.publishers if not p.topic_name.endswith(unrecorded)]
        self.result: MissionResult | None = None
        self.done = False
        # Deadlines, pacing and start-up are wall time: on the node's clock, with use_sim_time,
        # the tick would wait for the /clock that only the next step publishes.
        steady = RclpyClock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(0.01, self._tick, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        ground = (self.ground_in_pub, self.mission.ground_id) if self.station else (None, None)
        self.join = TeamJoin(self, self.keys, self.observation_pubs, *ground, self._connecting, self._stamp)
        self.display.heartbeat(self._stamp())
        self.create_timer(protocol.HEARTBEAT_PERIOD_S, lambda: self.display.heartbeat(self._stamp()), clock=steady)
        self.get_logger().info(f"world ready: scenario {scenario.name}, {n} UAVs, waiting for them")

    # --- connections and deadlines -------------------------------------------------------------
    def _tick(self) -> None:
        now, proto = time.monotonic(), self.proto
        if proto.wait is Wait.CONNECT:
            transit, recorded = self.mission.transit_world is not None, self.recorded
            # A UAV is ready once it answered a probe over its own topics, with its tag (a node
            # merely named like it, or a viewer reading them, proves nothing), and is matched.
            ready = [i for i in sorted(self.join.uavs) if graph.uav_connected(self, i, transit, recorded)]
            station_ready = self.join.station and graph.station_connected(self, recorded)
            recorder = not recorded or graph.recorder_hears(self, self.world_writers)
            self._apply(proto.connect(now, ready, station_ready, recorder))
        elif proto.wake_at is not None and now >= proto.wake_at:
            self._apply(proto.tick(now))

    def _connecting(self) -> bool:
        return self.proto.wait is Wait.CONNECT

    # --- messages in -------------------------------------------------------------------------------
    def _authentic(self, msg: Any, role: str, what: str, topic: str, as_bytes: Any = None) -> bool:
        """Whether ``msg`` carries its link's tag (``as_bytes``: it is the bytes of that type, as
        they came); if not, it is refused and counted."""
        if self.keys.verify_bytes(msg, as_bytes, role) if as_bytes is not None else self.keys.verify(msg, role):
            return True
        self.mission.refuse(what, "not authenticated")
        self.refusals.refuse(topic, f"auth_tag: not this mission's {role}")
        return False

    def _malformed(self, what: str, topic: str, exc: ValueError) -> None:
        self.mission.refuse(what, "malformed")
        self.refusals.refuse(topic, exc)

    def _on_radio(self, uav: int, raw: bytes) -> None:
        topic = protocol.radio_out_topic(uav)
        if not self._authentic(raw, uav_role(uav), "radio", topic, TeamMessage):  # once, over the bytes as they came
            return
        try:
            msg = splice.deserialize(raw, TeamMessage)
            # Every field as a UAV reads it: the world relays only messages a UAV can take.
            agent_conv.report_from_msg(msg, self.bounds)
            header = conv.report_header_from_msg(msg, *self.grid)
        except ValueError as exc:
            self._malformed("radio", topic, exc)
            return
        payload = Radioed(msg, splice.team_message_payload(raw, msg))
        self._apply(self.proto.radio(time.monotonic(), uav, payload, header))

    def _on_transit_radio(self, uav: int, msg: TransitReport) -> None:
        topic = protocol.transit_out_topic(uav)
        if not self._authentic(msg, uav_role(uav), "radio", topic):
            return
        try:
            header = conv.transit_header_from_msg(msg, *self.grid)
        except ValueError as exc:
            self._malformed("radio", topic, exc)
            return
        self._apply(self.proto.radio(time.monotonic(), uav, msg, header))

    def _on_ground_radio(self, msg: GroundReport) -> None:
        if not self._authentic(msg, GROUND_ROLE, "radio", protocol.GROUND_RADIO_OUT_TOPIC):
            return
        if self.join.station_answer(msg):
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
        self._apply(self.proto.ground(time.monotonic(), msg, header, PHASE_NAME.get(int(msg.phase))))

    def _on_command(self, topic_uav: int, raw: bytes) -> None:
        topic = protocol.command_topic(topic_uav)
        if not self._authentic(raw, uav_role(topic_uav), "command", topic, Command):
            return
        try:
            msg = splice.deserialize(raw, Command)
            if self.join.uav_answer(topic_uav, msg):  # the answer to a probe: this UAV hears the world
                return
            step, uav, control, revision, phase = conv.command_from_msg(msg)
        except ValueError as exc:
            self._malformed("command", topic, exc)
            return
        if uav != topic_uav:
            self.mission.refuse("command", "on another UAV's topic")
            return
        self._apply(self.proto.command(time.monotonic(), uav, step, control, revision, phase))

    # --- what the protocol decided, out --------------------------------------------------------------
    def _stamp(self) -> Any:
        return sim_time(self.mission.clock_step, self.step_period)

    def _apply(self, out: WorldEffects) -> None:
        self.refusals.take(out, self.get_logger())
        stamp = self._stamp()
        news: dict[int, Any] = {}
        for send in out.sends:  # the observations first: they start the UAVs' work
            p = send.payload
            if isinstance(p, Relayed):
                if p.news is not None and id(p.news) not in news:
                    news[id(p.news)] = plan_update_to_packet(p.news, 0.0)
                code = PHASE_CODE[p.phase]
                to_station = p.receiver == self.mission.ground_id
                pub, role = (
                    (self.ground_in_pub, GROUND_ROLE)
                    if to_station
                    else (self.radio_in_pubs[p.receiver], uav_role(p.receiver))
                )
                packet = None if p.news is None else news[id(p.news)]
                pub.publish(delivery_out(self.keys, role, p.step, p.receiver, p.payloads, stamp, code, packet))
            else:
                msg = self.keys.sign_bytes(conv.observation_to_msg(p, stamp), uav_role(p.uav))
                self.observation_pubs[p.uav].publish(msg)
        for start in out.began:
            self.display.step(start, stamp)
        if out.finished:
            self._finish()

    def _publish_diagnostics(self, always: bool = False) -> None:
        if self.proto.wait is not Wait.CONNECT:
            self.display.diagnostics(self._stamp(), always)

    def _finish(self) -> None:
        self.display.stats(self._stamp(), always=True)
        self._publish_diagnostics(always=True)
        self.result = self.mission.result()
        if self.out_dir is not None:
            try:
                self.result.write(self.out_dir / "results.json")
            except OutputError as exc:  # a full disk: the mission is lost, but said so, and no half file
                self.get_logger().error(f"could not write the mission's results: {exc}")
        self.done = not self.stay_up

    def leave_partial(self) -> None:
        """Stopped before the end (Ctrl-C, SIGTERM, ``--timeout``): a mission that had begun
        leaves what it had, as ``results.json`` flagged ``partial`` (why, the phase, the step).
        The driver (``run_mission.sh``) files it apart from any complete result."""
        if self.out_dir is None or self.proto.wait in (Wait.CONNECT, Wait.DONE):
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
