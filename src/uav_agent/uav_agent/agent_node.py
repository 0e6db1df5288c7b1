"""The UAV node: one process per UAV, a thin adapter over :class:`uav_coop.sim.agent.Agent`.

Per step k (see :mod:`uav_coop.protocol`): on its Observation it updates its own belief and
radios a TeamMessage; on the world's RadioDelivery for k it applies the teammates' messages
the channel let through, plans and sends its Command for k. It never subscribes to another
UAV's topics.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from nav_msgs.msg import OccupancyGrid, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray

from uav_agent import conversions as conv
from uav_coop import protocol
from uav_coop.estimation.teammates import POLICIES
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.search.planners import PlannerOptionError, available_planners
from uav_coop.sim.agent import Agent
from uav_coop.sim.mission import search_scenario
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.transit.agent import TransitAgent
from uav_coop.sim.transit.planning import transit_foraging, transit_smoothing
from uav_coop_msgs.msg import (
    Command,
    MissionStatus,
    Observation,
    RadioDelivery,
    ReferencePlan,
    TeammateEstimate,
    TeamMessage,
    TransitReport,
)
from uav_coop_ros import raw_delivery, splice
from uav_coop_ros.auth import PLAN_ROLE, Keyring, uav_role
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
    refuse_renamed,
    run_node,
    run_nodes,
    sim_time,
)
from uav_coop_ros.refusals import Refusals

PHASES = (Observation.PHASE_SEARCH, Observation.PHASE_TRANSIT)
#: Deliveries held for a step whose observation has not come yet: one is the protocol's most.
MAX_EARLY = 4
#: A UAV node younger than this (wall seconds) that meets another node of its id leaves
#: (the default of parameter twin_grace_s).
TWIN_GRACE_S = 5.0


PARAMETERS = (
    Param("uav_id", 0, "this UAV's index in the scenario's vehicle list", 0, 65535),
    Param("scenario", "default", "scenario file (YAML) or built-in name; the UAV reads only its public part"),
    Param("planner", "", f"planner ({', '.join(available_planners())}); empty: the scenario's planner"),
    Param("planner_options", "{}", 'planner options as a JSON object, e.g. {"assignment": "fixed"}'),
    Param("step_period_s", 1.0, "simulated seconds per step (message stamps)", 1e-6, 3600.0),
    Param("publish_every", 10, "publish the belief map and plan every N steps (0: never)", 0, 100000),
    Param(
        "teammates",
        "",
        "teammates between updates: naive (last received state) or olfo (predicted); empty: the scenario's",
    ),
    Param("key_file", "", "the mission's key file (64 hex digits, owner-only); empty: messages carry no tags"),
    Param("recorded", False, "the mission is recorded: join only once the recorder hears every writer too"),
    Param(
        "twin_grace_s",
        TWIN_GRACE_S,
        "wall seconds after its start in which this node leaves if another node runs its UAV id",
        0.0,
        3600.0,
    ),
    WORLD_GRACE,
    Param(
        "markov_order",
        -1,
        "order of the update-time Markov chain; -1: the scenario's (null there: chosen by BIC)",
        -1,
        8,
    ),
    Param(
        "seed",
        -1,
        "seed of the UAV's own random draws (the foraging model's sensing errors); -1: the scenario's, as the "
        "world's seed parameter",
        -1,
        2**31 - 1,
    ),
)


class AgentNode(Node):
    def __init__(self, node_name: str = "uav_agent", **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        declare(self, PARAMETERS)
        refuse_renamed(self, {"teammate_policy": "teammates"})
        self.add_on_set_parameters_callback(self._refuse_changes)

        uav_id = self.get_parameter("uav_id").value
        scenario = load_scenario(self.get_parameter("scenario").value)
        planner = self.get_parameter("planner").value or scenario.planner
        try:
            options = json.loads(self.get_parameter("planner_options").value)
        except json.JSONDecodeError as exc:
            raise ValueError(f"parameter planner_options: not JSON ({exc})") from None
        if not isinstance(options, dict):
            raise ValueError("parameter planner_options: must be a JSON object")
        self.step_period = float(self.get_parameter("step_period_s").value)
        if self.step_period <= 0:
            raise ValueError("parameter step_period_s: must be positive")
        self.publish_every = int(self.get_parameter("publish_every").value)
        teammates = scenario.teammates
        policy = self.get_parameter("teammates").value
        if policy:
            if policy not in POLICIES:
                raise ValueError(f"parameter teammates: must be one of {', '.join(POLICIES)}, got {policy!r}")
            teammates = replace(teammates, policy=policy)
        order = int(self.get_parameter("markov_order").value)
        if order >= 0:
            teammates = replace(teammates, order=order, max_order=max(order, teammates.max_order, 1))
        ground_cell = None if scenario.ground is None else scenario.ground.cell
        # An ingress mission (transit:) searches from the ingress points (uav_coop.sim.mission.search_scenario).
        # The search agent exists from the start, so that a bad planner option fails now.
        search = scenario if scenario.transit is None else search_scenario(scenario)
        self.agent = Agent(search.public, uav_id, planner, options, teammates, scenario.resend_window, ground_cell)
        self.uav_id = uav_id
        self.scenario = scenario
        self.n_uavs = len(scenario.public.vehicles)
        self.bounds = conv.Bounds.of(scenario)
        self.refusals = Refusals(self.get_logger())
        self.keys = Keyring.from_parameter(self.get_parameter("key_file").value)
        self.role = uav_role(uav_id)
        self.observation_topic = protocol.observation_topic(uav_id)
        self.radio_in_topic = protocol.radio_in_topic(uav_id)
        self.teammates = teammates.policy
        seed = int(self.get_parameter("seed").value)
        self.seed = scenario.seed if seed < 0 else seed
        self.transit_agent: TransitAgent | None = None
        self.phase = Observation.PHASE_SEARCH if scenario.transit is None else Observation.PHASE_TRANSIT
        self.last_stamp = sim_time(0, self.step_period)

        latched = qos_profile(protocol.LATCHED)
        self.belief_pub = self.create_publisher(OccupancyGrid, protocol.belief_topic(uav_id), latched)
        self.plan_pub = self.create_publisher(Path, protocol.plan_topic(uav_id), latched)
        # Every update of every teammate matters to a recorder, none to a late joiner.
        stats = qos_profile(protocol.STATS)
        self.teammates_pub = self.create_publisher(TeammateEstimate, protocol.teammates_topic(uav_id), stats)
        self.teammate_markers_pub = self.create_publisher(MarkerArray, protocol.teammate_markers_topic(uav_id), latched)
        if scenario.transit is None:
            self._create_endpoints()
        else:
            # Before take-off the UAV loads the station's reference path (revision 0, latched:
            # it may start before or after the ground node); its lock-step endpoints appear only
            # then, so the world starts the mission once every UAV has its path.
            self.create_subscription(
                ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, self._on_reference_plan, latched_reader()
            )

        self.current_step = -1
        self.planned_step = -1
        self.cpu_at_step0 = time.process_time()
        # A delivery for a step whose observation has not been processed yet: topics are
        # not ordered against each other.
        self.early: list[RadioDelivery | raw_delivery.DeliveryView] = []
        self.finished = False
        # A UAV started by hand must not outlive its world: the world's status writer no longer
        # alive (stopped, killed, or gone with its host) ends it.
        self.world_watch = PeerWatch(
            self, MissionStatus, self._world_gone, float(self.get_parameter("world_grace_s").value)
        )
        # Two nodes claiming one UAV id would both answer for it: the newcomer, meeting another
        # node of its name publishing its commands within its first seconds, leaves and says why.
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._born = self._steady.now().nanoseconds
        self.twin_grace_s = float(self.get_parameter("twin_grace_s").value)
        self.create_timer(0.5, self._check_twin, clock=self._steady)
        self.duplicate = False
        self.get_logger().info(
            f"UAV {uav_id} ready: scenario {scenario.name}, planner {planner}, teammates {teammates.policy}"
        )

    def _create_endpoints(self) -> None:
        uav_id = self.uav_id
        self.radio_pub = lockstep_publisher(self, TeamMessage, protocol.radio_out_topic(uav_id))
        if self.scenario.transit is not None:
            self.transit_pub = lockstep_publisher(self, TransitReport, protocol.transit_out_topic(uav_id))
        self.command_pub = lockstep_publisher(self, Command, protocol.command_topic(uav_id))
        writers = [self.radio_pub, self.command_pub] + ([self.transit_pub] if self.scenario.transit else [])

        def subscribe() -> None:
            lockstep_subscription(self, Observation, protocol.observation_topic(uav_id), self._on_observation)
            # Raw: a delivery of reports is read from its bytes (uav_coop_ros.raw_delivery)
            topic = protocol.radio_in_topic(uav_id)
            lockstep_subscription(self, RadioDelivery, topic, self._on_raw_delivery, raw=True)

        others = [self.belief_pub, self.plan_pub, self.teammates_pub, self.teammate_markers_pub]
        others += [self.curve_pub] if self.scenario.transit is not None else []
        self.recorded = bool(self.get_parameter("recorded").value)
        self.join = JoinWhenHeard(self, writers, subscribe, recorded=self.recorded, others=others)

    def _on_reference_plan(self, msg: ReferencePlan) -> None:
        if self.transit_agent is not None or msg.revision != 0:
            return  # replans reach the UAV over the radio, through the lossy links
        if not self.keys.verify(msg, PLAN_ROLE):
            self.refusals.refuse(protocol.REFERENCE_PLAN_TOPIC, "auth_tag: not this mission's ground station")
            return
        spec = self.scenario.transit
        assert spec is not None
        try:
            update = conv.plan_update_from_msg(msg, self.bounds)
            path = update.paths[self.uav_id]
        except (ValueError, KeyError) as exc:
            self.refusals.refuse(protocol.REFERENCE_PLAN_TOPIC, exc)
            return
        self.transit_agent = TransitAgent(
            self.uav_id,
            self.scenario,
            path,
            transit_foraging(spec),
            self.teammates,
            seed=self.seed,
            smoothing=transit_smoothing(spec),
        )
        self.curve_pub = self.create_publisher(
            Path, protocol.reference_curve_topic(self.uav_id), qos_profile(protocol.LATCHED)
        )
        self._publish_curve()
        self._create_endpoints()
        self.get_logger().info(f"reference path loaded ({len(path)} cells); ready for take-off")

    def _publish_curve(self) -> None:
        """The curve it flies now, latched (at take-off and after taking a replan)."""
        assert self.transit_agent is not None
        self.curve_pub.publish(conv.curve_to_msg(self.transit_agent.flyer.reference.points, self._stamp()))

    def _refuse_changes(self, params: list[Parameter]) -> SetParametersResult:
        return SetParametersResult(successful=False, reason="parameters are fixed for the mission")

    def _on_observation(self, msg: Observation) -> None:
        if not self.keys.verify(msg, self.role):
            self.refusals.refuse(self.observation_topic, "auth_tag: not this mission's world")
            return
        if msg.phase == Observation.PHASE_TRANSIT:
            self._on_transit_observation(msg)
            return
        obs = self._checked(conv.observation_from_msg, msg)  # before anything changes
        if obs is None:
            return
        if self.phase != Observation.PHASE_SEARCH:  # the ingress is over: the search begins
            self.phase = Observation.PHASE_SEARCH
            self.current_step = -1
            self.planned_step = -1
            self.early = [d for d in self.early if d.phase == Observation.PHASE_SEARCH]
        self.last_stamp = msg.header.stamp
        if obs.mission_over:
            cpu_ms = 1e3 * (time.process_time() - self.cpu_at_step0) / max(self.current_step + 1, 1)
            self.get_logger().info(f"mission over at step {obs.step}; this UAV used {cpu_ms:.2f} ms CPU per step")
            self._finish()
            return
        if obs.step <= self.current_step:
            return  # a repeat
        if self.current_step < 0:
            self.cpu_at_step0 = time.process_time()
        self.current_step = obs.step
        report = self.agent.observe(obs.step, obs.cell, obs.heading, obs.found_peak)
        self.radio_pub.publish(self.keys.sign(conv.report_to_msg(report, self._stamp()), self.role))
        early, self.early = self.early, []
        for delivery in early:
            self._on_delivery(delivery, verified=True)

    def _checked(self, convert: Any, msg: Observation) -> Any:
        """The observation ``convert`` makes of ``msg``, if it is valid and this UAV's; else it
        is refused (counted) and ``None``: a refused observation leaves no trace."""
        try:
            obs = convert(msg, self.bounds)
        except ValueError as exc:
            self.refusals.refuse(self.observation_topic, exc)
            return None
        if obs.uav_id != self.uav_id:
            self.refusals.refuse(
                self.observation_topic, f"Observation.uav_id: {obs.uav_id} on UAV {self.uav_id}'s topic"
            )
            return None
        return obs

    def _on_transit_observation(self, msg: Observation) -> None:
        obs = self._checked(conv.transit_observation_from_msg, msg)
        if obs is None:
            return
        if obs.mission_over:
            self.get_logger().warning(f"did not reach the ingress point by step {obs.step}: out of the mission")
            self._finish()
            return
        if self.transit_agent is None or self.phase != Observation.PHASE_TRANSIT or obs.step <= self.current_step:
            return  # a repeat
        if self.current_step < 0:
            self.cpu_at_step0 = time.process_time()
        self.current_step = obs.step
        self.last_stamp = msg.header.stamp
        report = self.transit_agent.observe(obs.step, obs.pose, obs.arrived, obs.threat)
        self.transit_pub.publish(self.keys.sign(conv.transit_report_to_msg(report, self._stamp()), self.role))
        early, self.early = self.early, []
        for delivery in early:
            self._on_delivery(delivery, verified=True)

    def _on_transit_delivery(self, msg: RadioDelivery | raw_delivery.DeliveryView) -> None:
        agent = self.transit_agent
        assert agent is not None
        # The world relays only messages it has checked: a delivery with any malformed part is
        # not the world's, and is refused whole before any of it is used.
        try:
            reports = [conv.transit_report_from_msg(r, self.bounds) for r in msg.transit_reports]
            news = [conv.plan_update_from_packet(p, self.bounds, broadcast=True) for p in msg.news]
            plans = [
                conv.plan_update_from_packet(plan, self.bounds)
                for beacon in msg.ground_reports
                for plan in beacon.plan
                if plan.revision > agent.revision  # the plan it flies already is no news
            ]
        except ValueError as exc:
            self.refusals.refuse(self.radio_in_topic, exc)
            return
        for report in reports:
            agent.receive(report)
        for update in news:  # no station: the replan every UAV has at once
            agent.receive_plan(update, int(msg.step))
            self._publish_curve()
            self.get_logger().info(f"step {msg.step}: the pop-up threat is known to all; flying the replan")
        for update in plans:
            before = agent.revision
            agent.receive_plan(update, int(msg.step))
            if agent.revision != before:
                self._publish_curve()
                self.get_logger().info(
                    f"step {msg.step}: took the station's plan revision {agent.revision} "
                    f"(planned at step {update.planned_step})"
                )
        if msg.step == self.current_step and self.planned_step < msg.step:
            self.planned_step = msg.step
            turn = agent.decide()
            command = conv.transit_command_to_msg(self.uav_id, self.current_step, turn, agent.revision, self._stamp())
            self.command_pub.publish(self.keys.sign(command, self.role))

    def _on_raw_delivery(self, raw: bytes) -> None:
        view = raw_delivery.decode(raw)
        if view is not None:
            self._on_delivery(view)
            return
        try:  # not one the reader decides (ground reports, transit, odd bytes): rclpy's
            msg = splice.deserialize(raw, RadioDelivery)
        except ValueError as exc:
            self.refusals.refuse(self.radio_in_topic, exc)
            return
        self._on_delivery(msg)

    def _authentic(self, msg: RadioDelivery | raw_delivery.DeliveryView) -> bool:
        if isinstance(msg, raw_delivery.DeliveryView):
            return self.keys.verify_canonical(msg.auth_tag, msg.canonical, self.role)
        return self.keys.verify(msg, self.role)

    def _on_delivery(self, msg: RadioDelivery | raw_delivery.DeliveryView, verified: bool = False) -> None:
        if not verified and not self._authentic(msg):
            self.refusals.refuse(self.radio_in_topic, "auth_tag: not this mission's world")
            return
        if msg.receiver != self.uav_id:
            self.refusals.refuse(
                self.radio_in_topic, f"RadioDelivery.receiver: {msg.receiver} on UAV {self.uav_id}'s topic"
            )
            return
        # A delivery may overtake its own step's observation (topics are not ordered against
        # each other), never more: anything further ahead, or beyond the mission, is refused.
        if not 0 <= msg.step <= self.current_step + 1 or msg.phase not in PHASES:
            self.refusals.refuse(
                self.radio_in_topic, f"RadioDelivery.step: {msg.step} (phase {msg.phase}) at step {self.current_step}"
            )
            return
        if msg.phase != self.phase:
            if msg.phase == Observation.PHASE_SEARCH:
                self._hold(msg)  # the search's first delivery before its first observation
            return
        if msg.step > self.current_step:
            self._hold(msg)
            return
        if msg.phase == Observation.PHASE_TRANSIT:
            self._on_transit_delivery(msg)
            return
        # A late delivery still informs the belief. The relay's order: sent step, then sender
        # (the ground station, id N, after the UAVs), as in the in-process runner. A delivery
        # with any malformed part is not the world's: refused whole, before any of it is used.
        try:
            reports = [conv.report_from_msg(m, self.bounds) for m in msg.messages]
            beacons = [conv.ground_report_from_msg(g, self.bounds) for g in msg.ground_reports]
            if any(r.sender == self.uav_id for r in reports):  # the relay never returns one's own
                raise ValueError(f"RadioDelivery.messages: a report from UAV {self.uav_id} itself")
        except ValueError as exc:
            self.refusals.refuse(self.radio_in_topic, exc)
            return
        arrivals: list[tuple[int, int, int, Any]] = [(r.step, r.sender, k, r) for k, r in enumerate(reports)]
        arrivals += [(g.step, g.sender, k, g) for k, g in enumerate(beacons)]
        for _, _, _, radio in sorted(arrivals, key=lambda a: a[:3]):
            if isinstance(radio, TeamReport):
                self.agent.receive(radio)
            else:
                self.agent.receive_ground(radio)
        if msg.step == self.current_step and self.planned_step < msg.step:
            self.planned_step = msg.step  # plan once per step
            self._plan()

    def _plan(self) -> None:
        plan = self.agent.decide()
        stamp = self._stamp()
        self.command_pub.publish(self.keys.sign(conv.command_to_msg(plan, self.current_step, stamp), self.role))
        if self.publish_every and self.current_step % self.publish_every == 0:
            self.belief_pub.publish(conv.belief_to_msg(self.agent.belief, stamp))
            self.plan_pub.publish(conv.plan_to_msg(plan, stamp))
            views = self.agent.teammate_views()
            for view in views:
                self.teammates_pub.publish(conv.teammate_estimate_to_msg(view, self.uav_id, stamp))
            self.teammate_markers_pub.publish(conv.teammate_markers(views, self.uav_id, self.current_step, stamp))

    def _check_twin(self) -> None:
        if self.finished or self.duplicate:
            return
        topic = protocol.command_topic(self.uav_id)
        # Only a node of this one's own name is a twin (start_uav.sh names it uavN); any other
        # publisher there is a stranger, whose messages the world refuses by their tags.
        twins = [i for i in self.get_publishers_info_by_topic(topic) if i.node_name == self.get_name()]
        if len(twins) <= 1:
            return
        young = (self._steady.now().nanoseconds - self._born) * 1e-9 < self.twin_grace_s
        if young and self.current_step < 0:
            self.get_logger().error(
                f"another node already runs UAV {self.uav_id} on this domain (two publishers on {topic}): leaving"
            )
            self.duplicate = True
            self._finish()
        else:
            self.get_logger().warning(
                f"another node claims UAV {self.uav_id} ({topic}); its messages are not this one's"
            )
            self.duplicate = True

    def _world_gone(self) -> None:
        if not self.finished:
            self.get_logger().warning("the world is gone (no live world writes /world/alive): leaving")
            self._finish()

    def _hold(self, msg: RadioDelivery | raw_delivery.DeliveryView) -> None:
        if len(self.early) >= MAX_EARLY:
            self.refusals.refuse(self.radio_in_topic, "RadioDelivery: too many deliveries ahead of their steps")
            return
        self.early.append(msg)

    def _finish(self) -> None:
        summary = self.refusals.summary()
        if summary:
            self.get_logger().warning(summary)
        self.finished = True

    def _stamp(self):
        """The simulated time of the step being answered (its observation's stamp)."""
        return self.last_stamp


def main(args: list[str] | None = None) -> int:
    return run_node(
        "uav_agent",
        AgentNode,
        lambda node: node.finished,
        (ScenarioError, PlannerOptionError, ValueError, KeyError),
        args,
        0.5,
    )


def parse_uav_ids(text: str) -> list[int]:
    """``0-7``, ``0,2,5`` or ``0-3,8``: UAV indices, ascending, each once. Raises
    ``ValueError`` naming what is wrong."""
    ids: set[int] = set()
    for part in (p.strip() for p in text.split(",")):
        low, dash, high = part.partition("-")
        if not low.isdigit() or (dash and not high.isdigit()):
            raise ValueError(f"UAV ids must look like 0, 0-7 or 0,2,5; got {text!r}")
        first, last = int(low), int(high) if dash else int(low)
        if last < first:
            raise ValueError(f"UAV ids: the range {part!r} runs backwards")
        if last >= 100_000:
            raise ValueError(f"UAV ids: {last} is not a UAV index of any scenario")
        ids.update(range(first, last + 1))
    return sorted(ids)


def main_many(args: list[str] | None = None) -> int:
    """Several UAV nodes (``uav<ID>``) in one process, on one executor:
    ``agents_node --uav-ids IDS --ros-args ...``; every other parameter is shared."""
    from rclpy.utilities import remove_ros_args

    argv = remove_ros_args(args if args is not None else sys.argv)[1:]
    if len(argv) != 2 or argv[0] != "--uav-ids":
        print(f"agents_node: expected --uav-ids IDS before --ros-args, got {argv}", file=sys.stderr)
        return 2
    try:
        ids = parse_uav_ids(argv[1])
    except ValueError as exc:
        print(f"agents_node: {exc}", file=sys.stderr)
        return 2

    def make(uav_id: int) -> Callable[[], AgentNode]:
        return lambda: AgentNode(f"uav{uav_id}", parameter_overrides=[Parameter("uav_id", value=uav_id)])

    return run_nodes(
        "uav_agent",
        [make(i) for i in ids],
        lambda node: node.finished,
        (ScenarioError, PlannerOptionError, ValueError, KeyError),
        args,
        0.5,
    )


if __name__ == "__main__":
    sys.exit(main())
