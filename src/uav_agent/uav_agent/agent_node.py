"""The UAV node: the I/O around :class:`uav_coop.sim.nodes.uav.UavProtocol`, which decides
what it does with which message when (:mod:`uav_coop.protocol` has the step cycle). It
converts, checks tags, publishes and keeps time; it never subscribes to another UAV's topics.
"""

from __future__ import annotations

import sys
import time

from nav_msgs.msg import Path
from rclpy.node import Node

from uav_agent import conversions as conv
from uav_agent.display import UavDisplay
from uav_agent.parameters import PARAMETERS, uav_protocol, uav_setup
from uav_coop import protocol
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.search.planner_api import SharedNegotiation
from uav_coop.search.planners import PlannerOptionError
from uav_coop.sim.mission import SEARCH
from uav_coop.sim.nodes.effects import Effects
from uav_coop.sim.nodes.uav import SearchCommand, TransitCommand
from uav_coop.sim.radio import TeamReport, TransitReport
from uav_coop_msgs.msg import (
    Command,
    Observation,
    RadioDelivery,
    ReferencePlan,
    TeamMessage,
)
from uav_coop_msgs.msg import TransitReport as TransitReportMsg
from uav_coop_ros import raw_delivery, splice
from uav_coop_ros.auth import PLAN_ROLE, Keyring, uav_role
from uav_coop_ros.chaos import CallbackChaos
from uav_coop_ros.node_tools import (
    JoinWhenHeard,
    PeerWatch,
    TwinWatch,
    declare,
    fixed_for_the_mission,
    latched_reader,
    lockstep_publisher,
    lockstep_subscription,
    qos_profile,
    refuse_renamed,
    run_node,
    sim_time,
)
from uav_coop_ros.refusals import Refusals


class AgentNode(Node):
    """Converts, publishes and keeps time; the protocol (:class:`UavProtocol`) decides."""

    def __init__(self, node_name: str = "uav_agent", negotiation: SharedNegotiation | None = None, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        values = declare(self, PARAMETERS)
        refuse_renamed(self, {"teammate_policy": "teammates"})
        self.add_on_set_parameters_callback(fixed_for_the_mission)
        uav_id = values["uav_id"]
        scenario = load_scenario(values["scenario"])
        setup = uav_setup(values, scenario)
        self.step_period = values["step_period_s"]
        self.proto = uav_protocol(uav_id, scenario, setup)  # a bad planner option fails now
        self.proto.agent.negotiation = negotiation  # UAVs packed in one process: agreeing views share
        self.uav_id, self.scenario = uav_id, scenario
        self.bounds = conv.Bounds.of(scenario)
        self.refusals = Refusals(self.get_logger())
        self.keys = Keyring.from_parameter(values["key_file"], self.get_namespace())
        self.role = uav_role(uav_id)
        self.last_stamp = sim_time(0, self.step_period)
        self.cpu_at_step0: float | None = None
        self.steps = 0
        self.chaos = CallbackChaos(self)

        self.display = UavDisplay(self, uav_id, values["publish_every"])
        # Two nodes with the key for one UAV would both answer: a newcomer hearing the other leaves.
        self.twins = TwinWatch(self, self.proto.command_topic, Command, values["twin_grace_s"], self._ours, self._twin)
        if scenario.transit is None:
            self._create_endpoints()
        else:
            # Before take-off the UAV loads the station's reference path (revision 0, latched:
            # it may start before or after the ground node); its lock-step endpoints appear only
            # then, so the world starts the mission once every UAV has its path.
            self.curve_pub = self.create_publisher(
                Path, protocol.reference_curve_topic(uav_id), qos_profile(protocol.LATCHED)
            )
            self.create_subscription(
                ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, self._on_reference_plan, latched_reader()
            )
        self.finished = False
        # A UAV started by hand must not outlive its world: no fresh heartbeat of it ends it.
        self.world_watch = PeerWatch(self, self.keys, self.refusals, self._world_gone, values["world_grace_s"])
        self.get_logger().info(
            f"UAV {uav_id} ready: scenario {scenario.name}, planner {setup.planner}, teammates {setup.teammates.policy}"
        )

    def _create_endpoints(self) -> None:
        uav_id = self.uav_id
        self.radio_pub = lockstep_publisher(self, TeamMessage, protocol.radio_out_topic(uav_id))
        writers = [self.radio_pub]
        if self.scenario.transit is not None:
            self.transit_pub = lockstep_publisher(self, TransitReportMsg, protocol.transit_out_topic(uav_id))
            writers.append(self.transit_pub)
        self.command_pub = self.twins.own(lockstep_publisher(self, Command, protocol.command_topic(uav_id)))
        writers.append(self.command_pub)

        def subscribe() -> None:
            observed = self.chaos.later(self._on_observation)
            lockstep_subscription(self, Observation, self.proto.observation_topic, observed, raw=True)
            # Raw: a delivery of reports is read from its bytes (uav_coop_ros.raw_delivery)
            topic = self.proto.radio_in_topic
            lockstep_subscription(self, RadioDelivery, topic, self.chaos.later(self._on_raw_delivery), raw=True)

        others = self.display.publishers + ([self.curve_pub] if self.scenario.transit is not None else [])
        recorded = bool(self.get_parameter("recorded").value)
        self.join = JoinWhenHeard(self, writers, subscribe, recorded=recorded, others=others)

    # --- messages in ---------------------------------------------------------------------------
    def _on_reference_plan(self, msg: ReferencePlan) -> None:
        if self.proto.transit_agent is not None or msg.revision != 0:
            return  # replans reach the UAV over the radio, through the lossy links
        if not self.keys.verify(msg, PLAN_ROLE):
            self.refusals.refuse(protocol.REFERENCE_PLAN_TOPIC, "auth_tag: not this mission's ground station")
            return
        try:
            update = conv.plan_update_from_msg(msg, self.bounds)
        except ValueError as exc:
            self.refusals.refuse(protocol.REFERENCE_PLAN_TOPIC, exc)
            return
        self._apply(self.proto.reference_plan(update))
        if self.proto.transit_agent is not None:
            self._create_endpoints()

    def _on_observation(self, raw: bytes) -> None:
        try:  # the world's tag over the bytes as they came, then the message
            msg = self.keys.opened(raw, Observation, self.role, "world")
        except ValueError as exc:
            self.refusals.refuse(self.proto.observation_topic, exc)
            return
        if msg.phase == Observation.PHASE_JOIN:  # the world's probe before the start: answer it
            answer = conv.join_answer_to_msg(self.uav_id, msg.header.stamp)
            self.command_pub.publish(self.keys.sign_bytes(answer, self.role))
            return
        transit = msg.phase == Observation.PHASE_TRANSIT
        try:
            obs = (conv.transit_observation_from_msg if transit else conv.observation_from_msg)(msg, self.bounds)
        except ValueError as exc:  # refused before anything changes: it leaves no trace
            self.refusals.refuse(self.proto.observation_topic, exc)
            return
        if self.cpu_at_step0 is None:
            self.cpu_at_step0 = time.process_time()
        out = self.proto.observation(obs)
        if not out.refused:  # what it answers carries this step's stamp
            self.last_stamp = msg.header.stamp
        self._apply(out)

    def _on_raw_delivery(self, raw: bytes) -> None:
        try:  # one tag, the world's, over the bytes as they came, before a byte is decoded
            if not self.keys.verify_bytes(raw, RadioDelivery, self.role):
                raise ValueError("auth_tag: not this mission's world")
            # rclpy decodes what the reader does not decide (ground reports, transit, odd bytes)
            msg = raw_delivery.decode(raw) or splice.deserialize(raw, RadioDelivery)
            delivery = conv.delivery_from_msg(msg, self.bounds, self.proto.revision)
        except ValueError as exc:  # any malformed part: not the world's, refused whole
            self.refusals.refuse(self.proto.radio_in_topic, exc)
            return
        self._apply(self.proto.delivery(delivery))

    # --- what the protocol decided, out ----------------------------------------------------------
    def _apply(self, out: Effects) -> None:
        self.refusals.take(out, self.get_logger())
        stamp = self.last_stamp
        for send in out.sends:
            p = send.payload
            if isinstance(p, TeamReport):
                self.radio_pub.publish(self.keys.sign_bytes(conv.report_to_msg(p, stamp), self.role))
            elif isinstance(p, TransitReport):
                self.transit_pub.publish(self.keys.sign(conv.transit_report_to_msg(p, stamp), self.role))
            elif isinstance(p, SearchCommand):
                self.steps += 1
                self.command_pub.publish(self.keys.sign_bytes(conv.command_to_msg(p.plan, p.step, stamp), self.role))
                self.display.show(self.proto.agent, p, stamp)
            elif isinstance(p, TransitCommand):
                self.steps += 1
                command = conv.transit_command_to_msg(p.uav, p.step, p.turn, p.revision, stamp)
                self.command_pub.publish(self.keys.sign_bytes(command, self.role))
            else:  # the curve it flies now, latched (at take-off and after taking a replan)
                self.curve_pub.publish(conv.curve_to_msg(p, stamp))
        if self.proto.finished and not self.finished:
            if self.proto.phase == SEARCH and self.cpu_at_step0 is not None:
                cpu_ms = 1e3 * (time.process_time() - self.cpu_at_step0) / max(self.steps, 1)
                self.get_logger().info(f"mission over; this UAV used {cpu_ms:.2f} ms CPU per step")
            self.display.flush()  # the latched belief and plan end on the last state, heard or not
            self._finish()

    # --- its peers -----------------------------------------------------------------------------
    def _ours(self, raw: bytes) -> bool:
        try:
            return self.keys.opened(raw, Command, self.role, "world").uav_id == self.uav_id
        except ValueError:
            return False

    def _twin(self, topic: str, proven: bool) -> None:
        if self.finished:
            return
        if proven:
            self.get_logger().error(f"another node with the mission key flies UAV {self.uav_id} ({topic}): leaving")
            self._finish()
        else:
            self.get_logger().warning(f"another node is named like this one ({topic}); its messages are not mine")

    def _world_gone(self) -> None:
        if not self.finished:
            self.get_logger().warning("the world is gone (no fresh heartbeat of it on world/alive): leaving")
            self._finish()

    def _finish(self) -> None:
        if summary := self.refusals.summary():
            self.get_logger().warning(summary)
        self.finished = True


USER_ERRORS = (ScenarioError, PlannerOptionError, ValueError, KeyError)


def main(args: list[str] | None = None) -> int:
    return run_node("uav_agent", AgentNode, lambda node: node.finished, USER_ERRORS, args, 0.5)


if __name__ == "__main__":
    sys.exit(main())
