"""The ground station node: the I/O around :class:`uav_coop.sim.nodes.station.StationProtocol`
(the repeater of a ``ground:`` section, the transit's replanner with a ``transit:`` one).

At start-up, with a ``transit:`` section, it plans eq. 1 on what is known before take-off
and publishes the plan (``ground/reference_plan``) and each UAV's path, latched: the UAVs
load their paths from there before take-off. Then it answers each delivery the protocol's
way and publishes each replan (revision 1, with its ``planning_ms``).
"""

from __future__ import annotations

import sys
import time

from nav_msgs.msg import Path
from rclpy.node import Node

from ground_planner import conversions as conv
from uav_coop import protocol
from uav_coop.model import Scenario
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.sim.nodes.station import Replan, TransitPacket, station_for
from uav_coop.sim.radio import GroundReport as GroundReportCore
from uav_coop.sim.transit.planning import offline_plan, pareto_set
from uav_coop_msgs.msg import (
    GroundReport,
    MissionStatus,
    ParetoFront,
    PlanPacket,
    RadioDelivery,
    ReferencePlan,
    TeamMessage,
)
from uav_coop_ros.auth import GROUND_ROLE, PLAN_ROLE, STATUS_ROLE, Keyring
from uav_coop_ros.chaos import CHAOS_PARAMETERS, CallbackChaos
from uav_coop_ros.node_tools import (
    WORLD_GRACE,
    JoinWhenHeard,
    Param,
    PeerWatch,
    declare,
    fixed_for_the_mission,
    latched_reader,
    lockstep_publisher,
    lockstep_subscription,
    qos_profile,
    run_node,
    sim_time,
)
from uav_coop_ros.refusals import Refusals

PARAMETERS = (
    Param("scenario", "default", "scenario file (YAML) or built-in name; it must have a ground: or a transit: section"),
    Param("step_period_s", 1.0, "simulated seconds per step (message stamps)", 1e-6, 3600.0),
    Param("key_file", "", "the mission's key file (64 hex digits, owner-only); empty: messages carry no tags"),
    Param("recorded", False, "the mission is recorded: join only once the recorder hears every writer too"),
    WORLD_GRACE,
    Param("pareto_sweep", 8, "λ vectors to solve for the Pareto set on ground/pareto_front (0: publish none)", 0, 1000),
    *CHAOS_PARAMETERS,
)


class GroundNode(Node):
    def __init__(self, node_name: str = "ground", **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        v = declare(self, PARAMETERS)
        self.add_on_set_parameters_callback(fixed_for_the_mission)
        scenario = load_scenario(v["scenario"])
        if scenario.ground is None and scenario.transit is None:
            raise ValueError(
                f"scenario {scenario.name} ({scenario.source}) has neither a ground: nor a transit: section"
            )
        self.step_period = v["step_period_s"]
        n = len(scenario.public.vehicles)
        self.bounds = conv.Bounds.of(scenario)
        self.refusals = Refusals(self.get_logger())
        self.keys = Keyring.from_parameter(v["key_file"], self.get_namespace())
        self.chaos = CallbackChaos(self)
        self.finished = False
        # Started by hand or not, the station leaves when its world does.
        self.world_watch = PeerWatch(self, self.keys, self.refusals, self._world_gone, v["world_grace_s"])
        latched = qos_profile(protocol.LATCHED)
        self.create_subscription(MissionStatus, protocol.MISSION_STATUS_TOPIC, self._on_status, latched_reader())
        self.proto = station_for(scenario, self.bounds.max_step)
        if scenario.ground is not None and self.proto is not None:
            cell = scenario.ground.cell
            self.radio_pub = lockstep_publisher(self, GroundReport, protocol.GROUND_RADIO_OUT_TOPIC)
            self.get_logger().info(
                f"ground station ready: scenario {scenario.name}, radio id {self.proto.station_id}, "
                f"cell ({cell[0] + 1}, {cell[1] + 1}), links: {scenario.ground.comms.describe()}"
            )
        self.packets: dict[int, PlanPacket] = {}  # the replan as radioed, by revision
        if scenario.transit is not None:
            # Latched (RELIABLE + TRANSIENT_LOCAL, depth 1): a UAV or viewer that joins late
            # still gets the current plan.
            self.plan_pub = self.create_publisher(ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, latched)
            self.path_pubs = [self.create_publisher(Path, protocol.reference_path_topic(i), latched) for i in range(n)]
            self._plan_offline(scenario)
            if v["pareto_sweep"] > 0:
                self.front_pub = self.create_publisher(ParetoFront, protocol.PARETO_FRONT_TOPIC, latched)
                self._publish_pareto_set(scenario, v["pareto_sweep"])
        if self.proto is not None:  # every writer exists now: a recorder must hear them all
            others = [getattr(self, a) for a in ("plan_pub", "front_pub") if hasattr(self, a)]
            delivered = self.chaos.later(self._on_delivery)
            self.join = JoinWhenHeard(
                self,
                [self.radio_pub],
                lambda: lockstep_subscription(self, RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, delivered, raw=True),
                recorded=v["recorded"],
                others=[*others, *getattr(self, "path_pubs", [])],
            )

    def _plan_offline(self, scenario: Scenario) -> None:
        """Eq. 1 on what is known before take-off; published at once (revision 0)."""
        t0 = time.perf_counter()
        solution = offline_plan(scenario)
        seconds = time.perf_counter() - t0
        stamp = sim_time(0, self.step_period)
        plan = conv.reference_plan_to_msg(solution, 0, stamp, planning_ms=1e3 * seconds)
        self.plan_pub.publish(self.keys.sign(plan, PLAN_ROLE))
        for i, path in enumerate(solution.paths):
            self.path_pubs[i].publish(conv.reference_path_to_msg(path, stamp))
        survival = ", ".join(f"{s:.3f}" for s in solution.survival)
        self.get_logger().info(
            f"reference paths for {len(solution.paths)} UAVs planned in {seconds:.3f} s; planned survival {survival}"
        )

    def _publish_pareto_set(self, scenario: Scenario, sweep: int) -> None:
        """The λ sweep's non-dominated plans, once, after the plan the UAVs wait for."""
        t0 = time.perf_counter()
        front, solved = pareto_set(scenario, sweep)
        self.front_pub.publish(conv.pareto_front_to_msg(front, solved, sim_time(0, self.step_period)))
        self.get_logger().info(
            f"Pareto set: {len(front)} non-dominated plans of {solved} λ vectors in {time.perf_counter() - t0:.2f} s"
        )

    def _on_delivery(self, raw: bytes) -> None:
        assert self.proto is not None  # subscribed only with a station
        topic = protocol.GROUND_RADIO_IN_TOPIC
        try:  # the world's tag over the bytes as they came, then the message
            msg = self.keys.opened(raw, RadioDelivery, GROUND_ROLE, "world")
            if msg.phase != protocol.PHASE_JOIN:
                delivery, refused = conv.station_delivery_from_msg(msg, self.proto.station_id, self.bounds)
        except ValueError as exc:
            self.refusals.refuse(topic, exc)
            return
        if msg.phase == protocol.PHASE_JOIN:  # the world's probe before the start: answer it
            answer = conv.join_answer_to_msg(self.proto.station_id, msg.header.stamp)
            self.radio_pub.publish(self.keys.sign(answer, GROUND_ROLE))
            return
        for why in refused:  # the reports it could not read; the others go on
            self.refusals.refuse(topic, why)
        out = self.proto.delivery(delivery)
        self.refusals.take(out, self.get_logger())
        for send in out.sends:
            self._publish(send.payload)

    def _publish(self, p: GroundReportCore[TeamMessage] | TransitPacket | Replan) -> None:
        if isinstance(p, Replan):
            stamp = sim_time(p.update.planned_step, self.step_period)
            self.plan_pub.publish(self.keys.sign(conv.plan_update_to_msg(p.update, stamp, p.planning_ms), PLAN_ROLE))
            for uav, path in p.update.paths.items():
                self.path_pubs[uav].publish(conv.reference_path_to_msg(path, stamp))
            return
        stamp = sim_time(p.step, self.step_period)
        if isinstance(p, TransitPacket):
            # Converted once per revision: every packet after the replan carries it.
            if p.plan is not None and p.plan.revision not in self.packets:
                self.packets[p.plan.revision] = conv.plan_update_to_packet(p.plan, p.planning_ms)
            packet = None if p.plan is None else self.packets[p.plan.revision]
            msg = conv.transit_ground_report_to_msg(p.sender, p.step, p.step, p.cell, packet, stamp)
        else:
            msg = conv.ground_report_to_msg(p, stamp)
        self.radio_pub.publish(self.keys.sign(msg, GROUND_ROLE))

    def _world_gone(self) -> None:
        if not self.finished:
            self.get_logger().warning("the world is gone (no fresh heartbeat of it on world/alive): leaving")
            self.finished = True

    def _on_status(self, msg: MissionStatus) -> None:
        if not self.keys.verify(msg, STATUS_ROLE):
            self.refusals.refuse(protocol.MISSION_STATUS_TOPIC, "auth_tag: not this mission's world")
            return
        if msg.state == MissionStatus.STATE_DONE and not self.finished:
            heard = "" if self.proto is None else f": {self.proto.summary()}"
            self.get_logger().info(f"mission over at step {msg.step}{heard}")
            if self.refusals.counts:
                self.get_logger().warning(self.refusals.summary())
            self.finished = True


def main(args: list[str] | None = None) -> int:
    return run_node("ground_node", GroundNode, lambda node: node.finished, (ScenarioError, ValueError), args, 0.5)


if __name__ == "__main__":
    sys.exit(main())
