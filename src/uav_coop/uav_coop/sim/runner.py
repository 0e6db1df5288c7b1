"""The in-process drivers of the mission engine (:mod:`uav_coop.sim.mission`).

:class:`LocalTeam` is the team as core objects in this process: one
:class:`~uav_coop.sim.nodes.uav.UavProtocol` per UAV around its
:class:`~uav_coop.sim.agent.Agent` and :class:`~uav_coop.sim.transit.agent.TransitAgent` (or
one shared planner when the team exchanges nothing), and the station's
:class:`~uav_coop.sim.nodes.station.StationProtocol`: the very protocol objects the ROS nodes
drive. :func:`fly` is the one loop: a :class:`~uav_coop.sim.schedule.Scheduler` carries their
messages and the :class:`~uav_coop.sim.nodes.world.WorldProtocol`'s, in the lock-step or on a
seeded schedule; :func:`run_mission`, :func:`run_transit` and :func:`run_ingress` (and the
benches and tests) use it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from uav_coop import protocol
from uav_coop.comms.channels import CommsSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.model import Scenario
from uav_coop.planning.foraging import ForagingConfig
from uav_coop.planning.pareto import ParetoConfig
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planner_api import SharedNegotiation
from uav_coop.search.planners import Plan, TeamView, VehicleState, create_planner
from uav_coop.sim.agent import Agent
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.mission import Deliveries, Mission, SearchObservation, StepStart, TransitObservation
from uav_coop.sim.nodes.effects import Effects
from uav_coop.sim.nodes.station import Replan, TransitPacket, station_delivery_for, station_for
from uav_coop.sim.nodes.uav import SearchCommand, TransitCommand, UavProtocol, delivery_for
from uav_coop.sim.nodes.world import Relayed, WorldEffects, WorldProtocol, WorldTiming
from uav_coop.sim.radio import (
    GroundHeader,
    GroundReport,
    PlanUpdate,
    TeamReport,
    TransitReport,
    ground_header,
    report_header,
    transit_header,
)
from uav_coop.sim.results import MissionResult, planner_timing
from uav_coop.sim.schedule import Chaos, Scheduler
from uav_coop.sim.transit.agent import TransitAgent
from uav_coop.sim.transit.planning import transit_smoothing
from uav_coop.sim.transit.result import TransitResult
from uav_coop.sim.transit.station import TransitStation
from uav_coop.sim.transit.world import TransitWorld

#: What the in-process team radios: the core twins of the ROS messages.
Payload = TeamReport | GroundReport[TeamReport] | TransitReport | PlanUpdate | None


class MissionTap(Protocol):
    """What a :class:`LocalTeam` tells a watcher as it answers (the in-process recording,
    :mod:`uav_coop.bag.record`, turns each into the message its ROS node publishes)."""

    def radioed(self, uav: int, payload: Payload) -> None:
        """UAV ``uav`` offered its report of this step to the radio."""

    def delivered(self, got: Deliveries[Payload]) -> None:
        """The relay delivered a step's radio traffic (before anyone read it)."""

    def station_radioed(self, payload: Payload, header: GroundHeader) -> None:
        """The station offered its report (search) or packet (transit) for the next step."""

    def replanned(self, update: PlanUpdate, planning_ms: float) -> None:
        """The station replanned the transit around a reported threat."""

    def decided(self, uav: int, step: int, control: Plan | float) -> None:
        """UAV ``uav`` decided step ``step``: its search plan, or its transit turn (rad)."""


class LocalTeam:
    """The UAVs and the station of ``mission`` as core objects in this process.

    ``planner_options``: the search planner's options (default: the scenario's);
    ``teammates``: the UAVs' model of teammates between updates (default: the scenario's);
    ``smooth``: transit references smoothed into Dubins-feasible curves (``False``: the grid
    polylines). ``record_plans``, if given, receives every search step's plans.
    ``observer(start, deliveries)``, if given, is called every step once the deliveries are
    in and before anyone decides (to inspect the team, e.g. ``team.agents``, mid-mission).

    ``plan_seconds`` holds each search step's planning time (the whole team's), and
    ``decide_seconds`` each single UAV's decision (agents only). ``tap``, if given, hears
    every report, delivery, station packet, replan and decision (:class:`MissionTap`).
    ``share_negotiation``: agents whose views agree share one team negotiation
    (:class:`~uav_coop.search.planner_api.SharedNegotiation`: the same plans, less work);
    ``False``: each plans alone, as the UAV nodes do.
    """

    def __init__(
        self,
        mission: Mission[Payload],
        *,
        planner_options: dict[str, Any] | None = None,
        teammates: TeammateModel | None = None,
        smooth: bool = True,
        record_plans: list[list[Plan]] | None = None,
        observer: Callable[[StepStart, Deliveries[Payload]], None] | None = None,
        tap: MissionTap | None = None,
        share_negotiation: bool = True,
    ) -> None:
        scenario = mission.scenario
        model = scenario.teammates if teammates is None else teammates
        options = scenario.planner_options if planner_options is None else planner_options
        pub = mission.search_scenario.public
        self.record_plans = record_plans
        self.observer = observer
        self.tap = tap
        self.on_start: Callable[[StepStart], None] | None = None
        self.world: WorldProtocol[Payload] | None = None  # the last flight's
        self._began: StepStart | None = None
        self._step_phase = "search"
        self.plan_seconds: list[float] = []
        self.decide_seconds: list[float] = []
        self.agents: list[Agent] = []
        self.shared: tuple[SearchBelief, Any] | None = None
        if mission.radio:
            # One planner name and options for all: agents whose views agree share a negotiation.
            self.negotiation = SharedNegotiation() if share_negotiation else None
            self.agents = [
                Agent(
                    pub,
                    i,
                    mission.planner,
                    dict(options),
                    model,
                    scenario.resend_window,
                    mission.ground_cell,
                    negotiation=self.negotiation,
                )
                for i in range(mission.n)
            ]
        else:
            self.shared = (
                SearchBelief(pub.peaks, pub.width, pub.height),
                create_planner(mission.planner, pub, **options),
            )
        self.transit_agents: list[TransitAgent] = []
        tw = mission.transit_world
        if tw is not None and mission.offline is not None:
            spec = scenario.transit
            assert spec is not None
            smoothing = transit_smoothing(spec) if smooth else None
            self.transit_agents = [
                TransitAgent(k, scenario, mission.offline.paths[k], tw.config, model.policy, smoothing=smoothing)
                for k in range(mission.n)
            ]

        self.uavs: list[UavProtocol] = []
        if mission.radio:
            self.uavs = [
                UavProtocol(i, agent, transit_agent=self.transit_agents[i] if self.transit_agents else None)
                for i, agent in enumerate(self.agents)
            ]
        transit = None if scenario.transit is None else scenario.transit.max_steps
        max_step = max(mission.search_scenario.public.k_max, transit or 0)
        flown = tw is not None and mission.offline is not None
        self.station_protocol = station_for(scenario, max_step, transit=flown, pareto=mission.pareto)
        proto = self.station_protocol
        self.station: GroundStation[Any] | None = None if proto is None else proto.repeater
        self.transit_station: TransitStation | None = None if proto is None else proto.planner
        self._routes: dict[str, str] = {}
        for i in range(mission.n):
            for topic in (protocol.observation_topic(i), protocol.radio_in_topic(i)):
                self._routes[topic] = "shared" if self.shared is not None else f"uav{i}"
            for topic in (protocol.radio_out_topic(i), protocol.transit_out_topic(i), protocol.command_topic(i)):
                self._routes[topic] = "world"
        self._routes[protocol.GROUND_RADIO_IN_TOPIC] = "ground"
        self._routes[protocol.GROUND_RADIO_OUT_TOPIC] = "world"
        self._step_plans: list[Plan] = []
        self._step_seconds = 0.0
        self._shared_seen: list[SearchObservation] = []
        self._observed: tuple[StepStart | None, Deliveries[Payload], set[str]] | None = None

    # --- the scheduler's Team ---------------------------------------------------------------
    def node_of(self, topic: str) -> str | None:
        return self._routes.get(topic)

    def step_of(self, topic: str, payload: Any) -> tuple[str, int] | None:
        if isinstance(payload, SearchObservation):
            return ("search", payload.step)
        if isinstance(payload, TransitObservation):
            return ("transit", payload.step)
        if isinstance(payload, Relayed) and topic == protocol.GROUND_RADIO_IN_TOPIC:
            return (payload.phase, payload.step)
        return None

    def handle(self, world: WorldProtocol[Payload], node: str, topic: str, payload: Any, now: float) -> Effects:
        """Hand one message to the node that reads it; what it sends back (heard by the tap)."""
        if node == "world":
            return self._to_world(world, topic, payload, now)
        if node == "ground":
            assert self.station_protocol is not None and isinstance(payload, Relayed)
            out = self.station_protocol.delivery(
                station_delivery_for(payload.step, payload.phase, payload.receiver, payload.payloads)
            )
            for send in out.sends:  # the tap hears them in the order sent: a replan before its packet
                if self.tap is not None and isinstance(send.payload, Replan):
                    self.tap.replanned(send.payload.update, send.payload.planning_ms)
                elif self.tap is not None and send.topic == protocol.GROUND_RADIO_OUT_TOPIC:
                    self.tap.station_radioed(*_station_radio(send.payload))
            self._observed_by("ground")
            return out
        if node == "shared":
            return self._shared(payload, world.mission)
        uav = self.uavs[int(node[3:])]
        t0 = time.perf_counter()  # the decision's time, when it decides (the planner's, mostly)
        if isinstance(payload, Relayed):
            out = uav.delivery(
                delivery_for(payload.step, payload.phase, payload.receiver, payload.payloads, payload.news)
            )
        else:
            out = uav.observation(payload)
        seconds = time.perf_counter() - t0
        for send in out.sends:
            p = send.payload
            if isinstance(p, SearchCommand):
                self.decide_seconds.append(seconds)
                self._step_seconds += seconds
                self._step_plans.append(p.plan)
                if self.tap is not None:
                    self.tap.decided(p.uav, p.step, p.plan)
            elif isinstance(p, TransitCommand):
                if self.tap is not None:
                    self.tap.decided(p.uav, p.step, p.turn)
            elif isinstance(p, (TeamReport, TransitReport)) and self.tap is not None:
                self.tap.radioed(uav.uav_id, p)
        if isinstance(payload, Relayed):
            self._observed_by(node)
        return out

    def _to_world(self, world: WorldProtocol[Payload], topic: str, payload: Any, now: float) -> WorldEffects:
        if isinstance(payload, TeamReport):
            out = world.radio(now, payload.sender, payload, report_header(payload))
        elif isinstance(payload, TransitReport):
            out = world.radio(now, payload.sender, payload, transit_header(payload))
        elif isinstance(payload, SearchCommand):
            out = world.command(now, payload.uav, payload.step, payload.plan.wanted_heading, 0, "search")
        elif isinstance(payload, TransitCommand):
            out = world.command(now, payload.uav, payload.step, payload.turn, payload.revision, "transit")
        else:
            body, header = _station_radio(payload)
            out = world.ground(now, body, header, "transit" if isinstance(payload, TransitPacket) else "search")
        self.world_effects(out)
        return out

    def world_effects(self, out: WorldEffects) -> None:
        """What the world did, as the team's watchers hear it: each step begun, each relay, each
        step's end (the search's plans and planning time)."""
        for got in out.relayed:
            if self.tap is not None:
                self.tap.delivered(got)
            if self.observer is not None:
                waiting = {f"uav{u}" for u in got.to_uav} | ({"ground"} if got.to_station is not None else set())
                self._observed = (self._began, got, waiting)
                self._observed_by(None)
        for _ in range(out.advanced):
            if self._step_phase == "search":
                self.plan_seconds.append(self._step_seconds)
                if self.record_plans is not None:
                    self.record_plans.append(sorted(self._step_plans, key=lambda p: p.vehicle_id))
            self._step_plans, self._step_seconds = [], 0.0
        for start in out.began:
            self._began = start
            self._step_phase = start.phase
            if self.on_start is not None:
                self.on_start(start)

    def _observed_by(self, node: str | None) -> None:
        """``observer`` hears a step once every receiver has taken its delivery."""
        if self._observed is None or self.observer is None:
            return
        start, got, waiting = self._observed
        waiting.discard(node or "")
        if not waiting:
            self._observed = None
            assert start is not None
            self.observer(start, got)

    def _shared(self, obs: Any, mission: Mission[Payload]) -> Effects:
        """Perfect communication, no radio: every vehicle sees every reading at once, so all
        beliefs are one and the planner plans the team once per step, when it has every live
        UAV's observation."""
        assert self.shared is not None
        out = Effects()
        if obs.over:
            return out
        self._shared_seen.append(obs)
        if len(self._shared_seen) < len(mission.live):
            return out
        seen, self._shared_seen = sorted(self._shared_seen, key=lambda o: o.uav), []
        belief, planner = self.shared
        for o in seen:
            belief.sense(o.cell, o.found_peak)
        t0 = time.perf_counter()
        plans = planner.plan(
            TeamView(seen[0].step, belief, tuple(VehicleState(o.uav, o.cell, o.heading) for o in seen))
        )
        self._step_seconds += time.perf_counter() - t0
        for plan in plans:
            self._step_plans.append(plan)
            out.send(protocol.command_topic(plan.vehicle_id), SearchCommand(plan.vehicle_id, seen[0].step, plan))
        return out


def _station_radio(payload: Any) -> tuple[Payload, GroundHeader]:
    """What the station radios, as the engine takes it: its report (search) or its plan
    (transit, ``None`` before it replanned), and the header."""
    if isinstance(payload, TransitPacket):
        return payload.plan, payload.header
    return payload, ground_header(payload)


def fly(
    mission: Mission[Payload],
    team: LocalTeam,
    *,
    max_steps: int | None = None,
    until: Callable[[], bool] | None = None,
    on_start: Callable[[StepStart], None] | None = None,
    chaos: Chaos | None = None,
    timing: WorldTiming | None = None,
) -> Mission[Payload]:
    """Run ``mission`` with ``team`` answering every step: the one in-process loop. The world,
    the UAVs and the station are their protocol objects (:mod:`uav_coop.sim.nodes`), their
    messages carried by the scheduler (:mod:`uav_coop.sim.schedule`): at once and in order
    (the lock-step), or on the schedule ``chaos`` draws, on a virtual clock with the world's
    ``timing``. It ends with the mission, or (the mission left unfinished) after
    ``max_steps`` steps or once ``until()`` is true (checked after each step).
    ``on_start(start)``, if given, hears each step the engine begins (the last one too: the
    farewells of a mission that is over)."""
    world: WorldProtocol[Payload] = WorldProtocol(mission, timing or WorldTiming(), 0.0, step_by_step=True)
    team.on_start = on_start
    steps = 0

    def between_steps() -> bool:
        nonlocal steps
        steps += 1
        return (max_steps is not None and steps >= max_steps) or (until is not None and until())

    Scheduler(world, team, chaos).run(world.connect(0.0, range(mission.n), True), between_steps)
    team.world = world
    return mission


def run_mission(
    scenario: Scenario,
    planner: str | None = None,
    planner_options: dict[str, Any] | None = None,
    *,
    with_bounds: bool = True,
    distributions: list[np.ndarray] | None = None,
    record_plans: list[list[Plan]] | None = None,
    mode: str = "agents",
    teammates: TeammateModel | None = None,
    starts: Mapping[int, tuple[Cell, int] | None] | None = None,
) -> MissionResult:
    """Run one search mission in process. ``planner``/``planner_options`` override the
    scenario's. ``record_plans``, if given, receives every step's plans (for inspection).

    ``mode``: ``"agents"`` (default) runs one :class:`~uav_coop.sim.agent.Agent` per vehicle
    that talks through the scenario's channel models: the exchange of the ROS system, whose
    ``results.json`` it equals. ``"shared"`` plans once per step on one shared belief (perfect
    communication only, no radio: the result has no ``messages`` and no ``beliefs``; the same
    flight, four times less planning, for studies). ``"auto"`` takes ``shared`` where it
    applies (perfect links, no ground station, no ``starts``) and ``agents`` otherwise.
    ``teammates`` overrides the scenario's policy for teammates between updates (naive or
    OLFO). ``starts`` places vehicles in the truth at ``(cell, heading)`` instead of their
    public start (after an ingress); ``None``: the vehicle is out of the mission from step 0.
    A scenario's ``transit:`` section is not flown here (see :func:`run_ingress`).
    """
    if mode not in ("auto", "shared", "agents"):
        raise ValueError(f"mode must be 'auto', 'shared' or 'agents', got {mode!r}")
    if mode == "shared" and not scenario.comms.perfect:
        raise ValueError("mode 'shared' assumes perfect communication; this scenario's links are not perfect")
    if mode == "shared" and (starts is not None or scenario.ground is not None):
        raise ValueError("mode 'shared' takes no starts and no ground station: use mode 'agents'")
    shared = mode == "shared" or (
        mode == "auto" and scenario.comms.perfect and scenario.ground is None and starts is None
    )
    model = scenario.teammates if teammates is None else teammates
    mission: Mission[Payload] = Mission(
        scenario,
        planner=planner,
        teammates=model.policy,
        transit=False,
        radio=not shared,
        starts=starts,
        with_bounds=with_bounds,
        distributions=distributions,
    )
    team = LocalTeam(mission, planner_options=planner_options, teammates=model, record_plans=record_plans)
    result = fly(mission, team).result()
    result.timing.update(planner_timing(team.plan_seconds, mission.n))
    return result


def run_transit(
    scenario: Scenario,
    pareto: ParetoConfig | None = None,
    foraging: ForagingConfig | None = None,
    comms: CommsSpec | None = None,
    teammates: str | None = None,
    world_out: list[TransitWorld] | None = None,
    smooth: bool = True,
) -> TransitResult:
    """Fly the scenario's transit phase alone (no search after it), in the lock-step exchange
    of the ROS system. ``comms`` and ``teammates`` (naive, olfo) override the scenario's
    links and teammate policy. Deterministic: the channel draws and the sensing errors (if
    any) are seeded by the scenario's seed. ``world_out`` receives the final world.
    ``smooth``: the UAVs fly their reference paths smoothed into Dubins-feasible curves
    (:mod:`uav_coop.planning.smoothing`); ``False``: the grid polylines."""
    if scenario.transit is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    policy = scenario.teammates.policy if teammates is None else teammates
    if policy not in ("naive", "olfo"):
        raise ValueError(f"teammates must be naive or olfo, got {policy!r}")
    flown = scenario if comms is None else replace(scenario, comms=comms)
    mission: Mission[Payload] = Mission(flown, teammates=policy, search=False, foraging=foraging, pareto=pareto)
    model = replace(flown.teammates, policy=policy)
    fly(mission, LocalTeam(mission, teammates=model, smooth=smooth))
    if world_out is not None and mission.transit_world is not None:
        world_out.append(mission.transit_world)
    return mission.transit_result()


def run_ingress(
    scenario: Scenario,
    planner: str | None = None,
    planner_options: dict[str, Any] | None = None,
    *,
    with_bounds: bool = True,
    teammates: TeammateModel | None = None,
) -> MissionResult:
    """Ingress then search (a scenario with a ``transit:`` section): fly the transit phase,
    then search from where it ended. The result is the search's :class:`MissionResult`
    (steps count from the search's step 0) with the transit's outcome under ``transit``.

    Every UAV that arrived starts the search at its transit goal's cell (the ingress point)
    with its final heading rounded to the nearest 45°; one that did not arrive within
    ``transit.max_steps`` takes no part in the search."""
    if scenario.transit is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    model = scenario.teammates if teammates is None else teammates
    mission: Mission[Payload] = Mission(scenario, planner=planner, teammates=model.policy, with_bounds=with_bounds)
    team = LocalTeam(mission, planner_options=planner_options, teammates=model)
    result = fly(mission, team).result()
    result.timing.update(planner_timing(team.plan_seconds, mission.n))
    return result
