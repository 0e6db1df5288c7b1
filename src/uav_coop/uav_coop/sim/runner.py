"""The in-process drivers of the mission engine (:mod:`uav_coop.sim.mission`).

:class:`LocalTeam` is the team as core objects in this process: one
:class:`~uav_coop.sim.agent.Agent` per UAV for the search (or one shared planner when the team
exchanges nothing), one :class:`~uav_coop.sim.transit.agent.TransitAgent` per UAV for the transit,
and the ground station (:class:`~uav_coop.sim.ground.GroundStation`,
:class:`~uav_coop.sim.transit.station.TransitStation`). It answers the engine exactly as the UAV and
ground processes answer the world node, in the same order: the station answers a step's
delivery at once with its report for the next step. :func:`fly` is the one loop over the
engine; :func:`run_mission`, :func:`run_transit` and :func:`run_ingress` (and the benches and
tests) use it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from uav_coop.comms.channels import CommsSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.model import Scenario
from uav_coop.planning.foraging import ForagingConfig
from uav_coop.planning.pareto import ParetoConfig
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan, TeamView, VehicleState, create_planner
from uav_coop.sim.agent import Agent
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.mission import Deliveries, Mission, SearchObservation, StepStart, TransitObservation
from uav_coop.sim.radio import (
    GroundHeader,
    GroundReport,
    PlanUpdate,
    TeamReport,
    TransitReport,
    ground_header,
    plan_record,
    report_header,
    transit_header,
)
from uav_coop.sim.results import MissionResult, planner_timing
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
    ) -> None:
        scenario = mission.scenario
        model = scenario.teammates if teammates is None else teammates
        options = scenario.planner_options if planner_options is None else planner_options
        pub = mission.search_scenario.public
        self.record_plans = record_plans
        self.observer = observer
        self.tap = tap
        self.plan_seconds: list[float] = []
        self.decide_seconds: list[float] = []
        self.agents: list[Agent] = []
        self.shared: tuple[SearchBelief, Any] | None = None
        if mission.radio:
            self.agents = [
                Agent(pub, i, mission.planner, dict(options), model, scenario.resend_window, mission.ground_cell)
                for i in range(mission.n)
            ]
        else:
            self.shared = (
                SearchBelief(pub.peaks, pub.width, pub.height),
                create_planner(mission.planner, pub, **options),
            )
        ground = scenario.ground
        self.station: GroundStation[TeamReport] | None = None
        if ground is not None:
            self.station = GroundStation(mission.n, ground.cell, mission.n, ground.repeat)
        self.transit_agents: list[TransitAgent] = []
        self.transit_station: TransitStation | None = None
        tw = mission.transit_world
        if tw is not None and mission.offline is not None:
            spec = scenario.transit
            assert spec is not None
            smoothing = transit_smoothing(spec) if smooth else None
            self.transit_agents = [
                TransitAgent(k, scenario, mission.offline.paths[k], tw.config, model.policy, smoothing=smoothing)
                for k in range(mission.n)
            ]
            if ground is not None:
                self.transit_station = TransitStation(scenario, mission.pareto)

    def step(self, mission: Mission[Payload], start: StepStart) -> None:
        """Answer one step the engine began."""
        if start.phase == "transit":
            self._transit_step(mission, start)
        elif self.shared is not None:
            self._shared_step(mission, start)
        else:
            self._search_step(mission, start)
        mission.advance()

    def _transit_step(self, mission: Mission[Payload], start: StepStart) -> None:
        for obs in start.observations:
            assert isinstance(obs, TransitObservation)
            report = self.transit_agents[obs.uav].observe(obs.step, obs.pose, obs.arrived, obs.threat)
            mission.offer_radio(obs.uav, report, transit_header(report))
            if self.tap is not None:
                self.tap.radioed(obs.uav, report)
        got = mission.relay()
        if self.tap is not None:
            self.tap.delivered(got)
        for uav, messages in got.to_uav.items():
            agent = self.transit_agents[uav]
            for message in messages:
                if isinstance(message, PlanUpdate):
                    agent.receive_plan(message, got.step)
                elif isinstance(message, TransitReport):
                    agent.receive(message)
            if got.news is not None:
                agent.receive_plan(got.news, got.step)
        if self.observer is not None:
            self.observer(start, got)
        station = self.transit_station
        if station is not None and got.to_station is not None:
            for message in got.to_station:  # in the order heard: the first threat report replans
                if isinstance(message, TransitReport):
                    update = station.receive(message, got.step)
                    if update is not None and self.tap is not None:
                        self.tap.replanned(update, station.replan_ms)
            plan = station.plan
            nxt = got.step + 1  # seq = step: one packet per step
            record = None if plan is None else plan_record(plan, station.replan_ms)
            mission.offer_ground(plan, GroundHeader(nxt, nxt, plan=record))
            if self.tap is not None:
                self.tap.station_radioed(plan, GroundHeader(nxt, nxt, plan=record))
        for uav in got.to_uav:
            agent = self.transit_agents[uav]
            turn = agent.decide()
            if self.tap is not None:
                self.tap.decided(uav, got.step, turn)
            mission.command(uav, got.step, turn, agent.revision)

    def _search_step(self, mission: Mission[Payload], start: StepStart) -> None:
        for obs in start.observations:
            assert isinstance(obs, SearchObservation)
            report = self.agents[obs.uav].observe(obs.step, obs.cell, obs.heading, obs.found_peak)
            mission.offer_radio(obs.uav, report, report_header(report))
            if self.tap is not None:
                self.tap.radioed(obs.uav, report)
        got = mission.relay()
        if self.tap is not None:
            self.tap.delivered(got)
        for uav, messages in got.to_uav.items():
            for message in messages:
                if isinstance(message, GroundReport):
                    self.agents[uav].receive_ground(message)
                elif isinstance(message, TeamReport):
                    self.agents[uav].receive(message)
        if self.station is not None and got.to_station is not None:
            for message in got.to_station:
                if isinstance(message, TeamReport):
                    self.station.receive(message)
            beacon = self.station.transmit(got.step + 1)
            mission.offer_ground(beacon, ground_header(beacon))
            if self.tap is not None:
                self.tap.station_radioed(beacon, ground_header(beacon))
        if self.observer is not None:
            self.observer(start, got)
        plans = []
        for uav in got.to_uav:
            t0 = time.perf_counter()
            plans.append(self.agents[uav].decide())
            self.decide_seconds.append(time.perf_counter() - t0)
            if self.tap is not None:
                self.tap.decided(uav, got.step, plans[-1])
        self.plan_seconds.append(sum(self.decide_seconds[-len(plans) :]) if plans else 0.0)
        self._command(mission, plans)

    def _shared_step(self, mission: Mission[Payload], start: StepStart) -> None:
        """Perfect communication, no radio: every vehicle sees every reading at once, so all
        beliefs are one and the planner plans the team once per step."""
        assert self.shared is not None
        belief, planner = self.shared
        vehicles = []
        for obs in start.observations:
            assert isinstance(obs, SearchObservation)
            belief.sense(obs.cell, obs.found_peak)
            vehicles.append(VehicleState(obs.uav, obs.cell, obs.heading))
        t0 = time.perf_counter()
        plans = planner.plan(TeamView(start.step, belief, tuple(vehicles)))
        self.plan_seconds.append(time.perf_counter() - t0)
        self._command(mission, plans)

    def _command(self, mission: Mission[Payload], plans: list[Plan]) -> None:
        if self.record_plans is not None:
            self.record_plans.append(plans)
        for plan in plans:
            mission.command(plan.vehicle_id, mission.step, plan.wanted_heading)


def fly(
    mission: Mission[Payload],
    team: LocalTeam,
    *,
    max_steps: int | None = None,
    until: Callable[[], bool] | None = None,
    on_start: Callable[[StepStart], None] | None = None,
) -> Mission[Payload]:
    """Run ``mission`` with ``team`` answering every step: the one in-process loop. It ends
    with the mission, or (the mission left unfinished) after ``max_steps`` steps or once
    ``until()`` is true (checked after each step). ``on_start(start)``, if given, hears each
    step the engine begins (the last one too: the farewells of a mission that is over)."""
    steps = 0
    while not mission.done and (max_steps is None or steps < max_steps):
        start = mission.begin_step()
        if on_start is not None:
            on_start(start)
        if mission.done:
            break
        team.step(mission, start)
        steps += 1
        if until is not None and until():
            break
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
