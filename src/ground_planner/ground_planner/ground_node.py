"""The ground station node, a thin adapter over the core: the team's radio repeater
(:class:`uav_coop.sim.ground.GroundStation`) when the scenario has a ``ground:`` section,
and the planner of the transit phase's Pareto reference paths
(:func:`uav_coop.planning.pareto.pareto_paths`) when it has a ``transit:`` section.

Repeater: on the world's delivery for step k (``/ground/radio_in``: the UAV reports its
uplinks let through) it answers at once with its ``GroundReport`` for step k + 1 on
``/ground/radio_out``, which repeats them (:mod:`uav_coop.protocol`).

Planner: at start-up it plans eq. 1 on what is known before take-off and publishes the plan
(``/ground/reference_plan``) and each UAV's path (``/uavN/reference_path``), latched: the
UAVs load their paths from there before take-off. In the transit phase it is the
:class:`uav_coop.sim.transit.station.TransitStation`: on the first UAV report of a pop-up threat
that its (lossy) uplinks let through it replans from the poses it has heard, republishes
the plan (revision 1) and radios it to the UAVs in every packet after that; the replan
latency is logged and carried in the plan (``planning_ms``).
"""

from __future__ import annotations

import sys
import time

from nav_msgs.msg import Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ground_planner import conversions as conv
from uav_coop import protocol
from uav_coop.planning.pareto import ParetoConfig, ParetoSolution
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.radio import PlanUpdate
from uav_coop.sim.transit.planning import offline_plan, pareto_set
from uav_coop.sim.transit.station import TransitStation
from uav_coop_msgs.msg import (
    GroundReport,
    MissionStatus,
    Observation,
    ParetoFront,
    PlanPacket,
    RadioDelivery,
    ReferencePlan,
    TeamMessage,
)
from uav_coop_ros.auth import GROUND_ROLE, PLAN_ROLE, STATUS_ROLE, Keyring
from uav_coop_ros.node_tools import (
    WORLD_GRACE,
    JoinWhenHeard,
    Param,
    PeerWatch,
    declare,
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
)


class GroundNode(Node):
    def __init__(self, node_name: str = "ground", **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        declare(self, PARAMETERS)
        self.add_on_set_parameters_callback(self._refuse_changes)
        scenario = load_scenario(self.get_parameter("scenario").value)
        if scenario.ground is None and scenario.transit is None:
            raise ValueError(
                f"scenario {scenario.name} ({scenario.source}) has neither a ground: nor a transit: section"
            )
        self.step_period = float(self.get_parameter("step_period_s").value)
        if self.step_period <= 0:
            raise ValueError("parameter step_period_s: must be positive")
        n = len(scenario.public.vehicles)
        self.n_uavs = n
        self.bounds = conv.Bounds.of(scenario)
        self.refusals = Refusals(self.get_logger())
        self.keys = Keyring.from_parameter(self.get_parameter("key_file").value)
        self.last_step = -1
        self.phase = Observation.PHASE_TRANSIT if scenario.transit is not None else Observation.PHASE_SEARCH
        self.transit_station: TransitStation | None = None
        self.plan_packet: PlanPacket | None = None  # the replan, as radioed in every transit packet
        self.finished = False
        # Started by hand or not, the station leaves when its world does.
        self.world_watch = PeerWatch(
            self, MissionStatus, self._world_gone, float(self.get_parameter("world_grace_s").value)
        )
        latched = qos_profile(protocol.LATCHED)
        self.create_subscription(MissionStatus, protocol.MISSION_STATUS_TOPIC, self._on_status, latched_reader())
        self.station: GroundStation[TeamMessage] | None = None
        if scenario.ground is not None:
            self.station = GroundStation(protocol.ground_id(n), scenario.ground.cell, n, scenario.ground.repeat)
            self.radio_pub = lockstep_publisher(self, GroundReport, protocol.GROUND_RADIO_OUT_TOPIC)
            cell = scenario.ground.cell
            self.get_logger().info(
                f"ground station ready: scenario {scenario.name}, radio id {self.station.station_id}, "
                f"cell ({cell[0] + 1}, {cell[1] + 1}), links: {scenario.ground.comms.describe()}"
            )
        if scenario.transit is not None:
            # Latched (RELIABLE + TRANSIENT_LOCAL, depth 1): a UAV or viewer that joins late
            # still gets the current plan.
            self.plan_pub = self.create_publisher(ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, latched)
            self.path_pubs = [self.create_publisher(Path, protocol.reference_path_topic(i), latched) for i in range(n)]
            self.plan = self._plan_offline(scenario)
            sweep = int(self.get_parameter("pareto_sweep").value)
            if sweep > 0:
                self.front_pub = self.create_publisher(ParetoFront, protocol.PARETO_FRONT_TOPIC, latched)
                self._publish_pareto_set(scenario, sweep)
            if scenario.ground is not None:
                self.transit_station = TransitStation(scenario, ParetoConfig())
        self.recorded = bool(self.get_parameter("recorded").value)
        if self.station is not None:  # every writer exists now: a recorder must hear them all
            others = [getattr(self, a) for a in ("plan_pub", "front_pub") if hasattr(self, a)]
            self.join = JoinWhenHeard(
                self,
                [self.radio_pub],
                lambda: lockstep_subscription(self, RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, self._on_delivery),
                recorded=self.recorded,
                others=[*others, *getattr(self, "path_pubs", [])],
            )

    def _plan_offline(self, scenario) -> ParetoSolution:
        """Eq. 1 on what is known before take-off; published at once (revision 0)."""
        t0 = time.perf_counter()
        solution = offline_plan(scenario)
        seconds = time.perf_counter() - t0
        stamp = sim_time(0, self.step_period)
        self.plan_pub.publish(
            self.keys.sign(conv.reference_plan_to_msg(solution, 0, stamp, planning_ms=1e3 * seconds), PLAN_ROLE)
        )
        for i, path in enumerate(solution.paths):
            self.path_pubs[i].publish(conv.reference_path_to_msg(path, stamp))
        survival = ", ".join(f"{s:.3f}" for s in solution.survival)
        self.get_logger().info(
            f"reference paths for {len(solution.paths)} UAVs planned in {seconds:.3f} s; planned survival {survival}"
        )
        return solution

    def _publish_pareto_set(self, scenario, sweep: int) -> None:
        """The λ sweep's non-dominated plans, once, after the plan the UAVs wait for."""
        t0 = time.perf_counter()
        front, solved = pareto_set(scenario, sweep)
        self.front_pub.publish(conv.pareto_front_to_msg(front, solved, sim_time(0, self.step_period)))
        self.get_logger().info(
            f"Pareto set: {len(front)} non-dominated plans of {solved} λ vectors in {time.perf_counter() - t0:.2f} s"
        )

    def _refuse_changes(self, params: list[Parameter]) -> SetParametersResult:
        return SetParametersResult(successful=False, reason="parameters are fixed for the mission")

    def _on_delivery(self, msg: RadioDelivery) -> None:
        assert self.station is not None  # subscribed only with a station
        if not self.keys.verify(msg, GROUND_ROLE):
            self.refusals.refuse(protocol.GROUND_RADIO_IN_TOPIC, "auth_tag: not this mission's world")
            return
        if msg.phase == Observation.PHASE_TRANSIT:
            if self.phase == Observation.PHASE_TRANSIT and self.transit_station is not None:
                self._on_transit_delivery(msg)
            return
        if self.phase != Observation.PHASE_SEARCH:  # the ingress is over: the repeater's turn
            self.phase = Observation.PHASE_SEARCH
            self.last_step = -1
        try:
            reports, refused = conv.uplink_from_msg(msg, self.station.station_id, self.bounds)
        except ValueError as exc:
            self.refusals.refuse(protocol.GROUND_RADIO_IN_TOPIC, exc)
            return
        if msg.step <= self.last_step:
            return  # a repeat
        for why in refused:
            self.refusals.refuse(protocol.GROUND_RADIO_IN_TOPIC, why)
        self.last_step = int(msg.step)
        for report in reports:
            self.station.receive(report)
        step = self.last_step + 1
        report = conv.ground_report_to_msg(self.station.transmit(step), sim_time(step, self.step_period))
        self.radio_pub.publish(self.keys.sign(report, GROUND_ROLE))

    def _on_transit_delivery(self, msg: RadioDelivery) -> None:
        station = self.transit_station
        assert station is not None
        if msg.receiver != self.bounds.ground_id or not 0 <= msg.step <= self.bounds.max_step:
            self.refusals.refuse(
                protocol.GROUND_RADIO_IN_TOPIC, f"RadioDelivery: receiver {msg.receiver}, step {msg.step}"
            )
            return
        if msg.step <= self.last_step:
            return  # a repeat
        self.last_step = int(msg.step)
        for k, radio in enumerate(msg.transit_reports):  # in the order heard: the first threat report replans
            try:
                report = conv.transit_report_from_msg(radio, self.bounds)
            except ValueError as exc:
                self.refusals.refuse(protocol.GROUND_RADIO_IN_TOPIC, f"transit_reports[{k}]: {exc}")
                continue
            update = station.receive(report, self.last_step)
            if update is not None:
                self._publish_replan(update, station.replan_ms)
        step = self.last_step + 1
        stamp = sim_time(step, self.step_period)
        # seq = step: one packet per step, as the in-process runner numbers them
        packet = conv.transit_ground_report_to_msg(
            self.station.station_id, step, step, self.station.cell, self.plan_packet, stamp
        )
        self.radio_pub.publish(self.keys.sign(packet, GROUND_ROLE))

    def _publish_replan(self, update: PlanUpdate, planning_ms: float) -> None:
        stamp = sim_time(update.planned_step, self.step_period)
        self.plan_packet = conv.plan_update_to_packet(update, planning_ms)
        self.plan_pub.publish(self.keys.sign(conv.plan_update_to_msg(update, stamp, planning_ms), PLAN_ROLE))
        for uav, path in update.paths.items():
            self.path_pubs[uav].publish(conv.reference_path_to_msg(path, stamp))
        threat = update.threats[0]
        self.get_logger().info(
            f"step {update.planned_step}: pop-up threat reported at ({threat.centre[0] + 1:g}, "
            f"{threat.centre[1] + 1:g}); replanned {len(update.paths)} UAVs in {planning_ms:.1f} ms (revision "
            f"{update.revision}), radioing it in every packet"
        )

    def _world_gone(self) -> None:
        if not self.finished:
            self.get_logger().warning("the world is gone (no live world writes /world/alive): leaving")
            self.finished = True

    def _on_status(self, msg: MissionStatus) -> None:
        if not self.keys.verify(msg, STATUS_ROLE):
            self.refusals.refuse(protocol.MISSION_STATUS_TOPIC, "auth_tag: not this mission's world")
            return
        if msg.state == MissionStatus.STATE_DONE and not self.finished:
            heard = (
                ""
                if self.station is None
                else (
                    f": heard {sum(s.received for s in self.station.reception.values())} UAV reports, "
                    f"repeated {self.station.repeated}"
                )
            )
            self.get_logger().info(f"mission over at step {msg.step}{heard}")
            if self.refusals.counts:
                self.get_logger().warning(self.refusals.summary())
            self.finished = True


def main(args: list[str] | None = None) -> int:
    return run_node("ground_node", GroundNode, lambda node: node.finished, (ScenarioError, ValueError), args, 0.5)


if __name__ == "__main__":
    sys.exit(main())
