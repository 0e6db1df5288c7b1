"""In-process lock-step mission runner with perfect communication (seed 001 §2.1).

Every step: the planner plans on the shared belief (perfect communication: every vehicle
sees every reading of every other at once, so all vehicles' beliefs are one), the world
applies the controls, every vehicle senses its new cell and the readings update the
belief (eq. 5, ideal map flattening). The mission ends when all targets are found or at
``k_max``. ``steps`` is the step at which the last target was found, else ``k_max``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uav_coop.estimation.teammates import TeammateModel
from uav_coop.scenario import Scenario, to_paper
from uav_coop.search import bounds
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan, TeamView, VehicleState, create_planner
from uav_coop.sim.world import World

if TYPE_CHECKING:
    from uav_coop.sim.relay import Relay

RESULTS_FORMAT = "uav_coop.results/1"


@dataclass
class MissionResult:
    """Outcome of one mission. :meth:`to_dict` is the ``results.json`` document; every
    field but ``timing`` is a deterministic function of the scenario and seed."""

    scenario: str
    seed: int
    algorithm: str
    steps: int
    k_max: int
    all_found: bool
    credits: int
    max_credits: int
    targets: list[dict[str, Any]]
    trajectories: list[list[list[int]]]  # per vehicle: [[x, y, heading_deg], ...] from k = 0
    bounds: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    #: Radio ground truth (totals and per directed link); ``None`` for the shared runner,
    #: which exchanges no messages.
    messages: dict[str, Any] | None = None
    #: How far the UAVs' maps drifted apart (:func:`belief_divergence`), per step; agents only.
    beliefs: dict[str, Any] | None = None
    #: The UAVs' policy for teammates between updates (naive or olfo).
    teammates: str = "naive"
    #: The transit (ingress) phase before the search, if the scenario has one
    #: (:meth:`uav_coop.sim.transit.TransitResult.to_dict`).
    transit: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": RESULTS_FORMAT,
            "scenario": self.scenario,
            "seed": self.seed,
            "algorithm": self.algorithm,
            "teammates": self.teammates,
            "steps": self.steps,
            "k_max": self.k_max,
            "all_found": self.all_found,
            "credits": self.credits,
            "max_credits": self.max_credits,
            "targets": self.targets,
            "vehicles": [{"id": i, "trajectory": t} for i, t in enumerate(self.trajectories)],
            "bounds": self.bounds,
            "messages": self.messages,
            "beliefs": self.beliefs,
            **({} if self.transit is None else {"transit": self.transit}),
            "timing": self.timing,
        }

    def mission_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without wall-clock timing: equal for equal scenario and seed."""
        d = self.to_dict()
        d.pop("timing")
        if d.get("transit") is not None:
            d["transit"] = {k: v for k, v in d["transit"].items() if k != "timing"}
        return d

    def write(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        tmp.replace(path)  # never leave a half-written results file


def mission_bounds(scenario: Scenario, distributions: list[np.ndarray] | None = None) -> dict[str, Any]:
    """Oracle makespan and coverage-rate bound for a scenario. ``distributions`` are the
    target distributions for the coverage bound; default: the prior peaks, normalised."""
    pub = scenario.public
    starts = [(v.start, v.heading) for v in pub.vehicles]
    oracle = bounds.oracle_makespan(starts, [t.cell for t in scenario.truth.targets], pub.width, pub.height)
    if distributions is None:
        belief = SearchBelief(pub.peaks, pub.width, pub.height)
        distributions = bounds.prior_distributions(belief.components)
        basis = "prior"
    else:
        basis = "given"
    coverage = bounds.coverage_bound(starts, distributions, pub.k_max, pub.width, pub.height)
    return {"oracle_makespan": oracle, "coverage_bound": round(coverage, 3), "coverage_distribution": basis}


def run_mission(
    scenario: Scenario,
    algorithm: str | None = None,
    planner_options: dict[str, Any] | None = None,
    *,
    with_bounds: bool = True,
    distributions: list[np.ndarray] | None = None,
    record_plans: list[list[Plan]] | None = None,
    mode: str = "auto",
    teammates: TeammateModel | None = None,
    starts: Mapping[int, tuple[Cell, int] | None] | None = None,
) -> MissionResult:
    """Run one mission in process. ``algorithm``/``planner_options`` override the
    scenario's. ``record_plans``, if given, receives every step's plans (for inspection).

    ``mode``: ``"shared"`` plans once per step on one shared belief (perfect communication
    only); ``"agents"`` runs one :class:`~uav_coop.sim.agent.Agent` per vehicle that talks
    through the scenario's channel models, exactly the exchange of the ROS system;
    ``"auto"`` (default) takes ``shared`` for perfect links without a ground station and
    ``agents`` otherwise. Under
    perfect links both give the same mission (nobody is ever stale, so the teammate policy
    makes no difference there). ``teammates`` overrides the scenario's policy for teammates
    between updates (naive or OLFO). ``starts`` (agents only) places vehicles in the truth
    at ``(cell, heading)`` instead of their public start (after an ingress); ``None``: the
    vehicle is out of the mission from step 0 (it never reached the search area).
    """
    if mode not in ("auto", "shared", "agents"):
        raise ValueError(f"mode must be 'auto', 'shared' or 'agents', got {mode!r}")
    if mode == "shared" and not scenario.comms.perfect:
        raise ValueError("mode 'shared' assumes perfect communication; this scenario's links are not perfect")
    model = scenario.teammates if teammates is None else teammates
    if starts is not None and mode == "shared":
        raise ValueError("starts needs mode 'agents' (or 'auto')")
    if mode == "agents" or (
        mode == "auto" and (not scenario.comms.perfect or scenario.ground is not None or starts is not None)
    ):
        return _run_agents(
            scenario, algorithm, planner_options, with_bounds, distributions, record_plans, model, starts
        )
    pub = scenario.public
    name = (algorithm or scenario.algorithm).lower()
    options = scenario.planner_options if planner_options is None else planner_options
    planner = create_planner(name, pub, **options)
    belief = SearchBelief(pub.peaks, pub.width, pub.height)
    world = World(pub, scenario.truth)
    trajectories: list[list[list[int]]] = [[] for _ in pub.vehicles]

    def sense() -> None:
        for reading in world.sense():
            belief.sense(reading.cell, reading.found_peak)

    record_states(world, trajectories)
    sense()
    plan_seconds: list[float] = []
    while not world.all_found and world.step < pub.k_max:
        view = TeamView(world.step, belief, tuple(world.states[v] for v in sorted(world.states)))
        t0 = time.perf_counter()
        plans = planner.plan(view)
        plan_seconds.append(time.perf_counter() - t0)
        if record_plans is not None:
            record_plans.append(plans)
        world.advance({p.vehicle_id: p.wanted_heading for p in plans})
        record_states(world, trajectories)
        sense()
    return build_result(scenario, name, world, trajectories, plan_seconds, with_bounds, distributions, None)


def _run_agents(
    scenario: Scenario,
    algorithm: str | None,
    planner_options: dict[str, Any] | None,
    with_bounds: bool,
    distributions: list[np.ndarray] | None,
    record_plans: list[list[Plan]] | None,
    teammates: TeammateModel,
    starts: Mapping[int, tuple[Cell, int] | None] | None = None,
) -> MissionResult:
    """One agent per vehicle, radio through the relay; the lock-step exchange of the ROS
    system: observe (own reading) → radio → relay → plan → command → advance."""
    from uav_coop.sim.agent import Agent, TeamReport, report_size
    from uav_coop.sim.ground import GroundReport, GroundStation, ground_report_bytes
    from uav_coop.sim.relay import Relay

    pub = scenario.public
    name = (algorithm or scenario.algorithm).lower()
    options = scenario.planner_options if planner_options is None else planner_options
    spec = scenario.ground
    ground_cell = None if spec is None else spec.cell
    agents = [
        Agent(pub, i, name, dict(options), teammates, scenario.resend_window, ground_cell)
        for i in range(len(pub.vehicles))
    ]
    relay: Relay[TeamReport | GroundReport[TeamReport]] = Relay(
        scenario.comms, scenario.seed, len(agents), None if spec is None else spec.comms
    )
    station: GroundStation[TeamReport] | None = None
    if spec is not None:
        station = GroundStation(len(agents), spec.cell, len(agents), spec.repeat)
    world = World(pub, scenario.truth)
    place(world, starts)
    trajectories: list[list[list[int]]] = [[] for _ in pub.vehicles]
    plan_seconds: list[float] = []
    divergence: list[tuple[float, float]] = []
    record_states(world, trajectories)
    while True:
        readings = world.sense()
        if world.all_found or world.step >= pub.k_max:
            break  # as the ROS world: the last observation ends the mission, nobody radios
        reports = {
            r.vehicle_id: agents[r.vehicle_id].observe(
                world.step, r.cell, world.states[r.vehicle_id].heading, r.found_peak
            )
            for r in readings
        }
        positions = {vid: state.cell for vid, state in world.states.items()}
        if station is not None:
            positions[station.station_id] = station.cell
        for sender in sorted(reports):
            report = reports[sender]
            relay.offer(
                sender,
                world.step,
                positions,
                relay.nodes,
                report,
                size_bytes=report_size(report),
                seq=report.seq,
            )
        if station is not None and world.step >= 1:  # at step 0 it has heard nothing yet
            beacon = station.transmit(world.step)
            relay.offer(
                station.station_id,
                world.step,
                positions,
                range(len(agents)),
                beacon,
                size_bytes=ground_report_bytes(beacon),
                seq=beacon.seq,
            )
        for receiver, delivered in sorted(relay.collect(world.step).items()):
            for message in delivered:
                if isinstance(message, GroundReport):
                    agents[receiver].receive_ground(message)
                elif station is not None and receiver == station.station_id:
                    station.receive(message)
                else:
                    agents[receiver].receive(message)
        t0 = time.perf_counter()
        plans = [agent.decide() for agent in agents if agent.vehicle_id not in world.lost]
        plan_seconds.append(time.perf_counter() - t0)
        divergence.append(belief_divergence([a.belief.visited for a in agents]))
        if record_plans is not None:
            record_plans.append(plans)
        world.advance({p.vehicle_id: p.wanted_heading for p in plans})
        record_states(world, trajectories)
    links = relay_summary(relay, world.step)
    if station is not None:
        links["ground"] = station.to_dict()
    result = build_result(scenario, name, world, trajectories, plan_seconds, with_bounds, distributions, links)
    result.beliefs = divergence_summary(divergence)
    result.teammates = teammates.policy
    return result


def belief_divergence(visited: list[np.ndarray]) -> tuple[float, float]:
    """How far the UAVs' maps are apart at one step, from their visited masks (each (W, H)
    bool): ``(divergence, knowledge_gap)``. Divergence: the mean over pairs of the Jaccard
    distance ``|V_i xor V_j| / |V_i or V_j|``. Knowledge gap: the mean over UAVs of the share
    of the team's sensed cells (the union) that UAV does not know. Both are 0 under perfect
    links and at most 1."""
    union = np.logical_or.reduce(visited)
    total = int(union.sum())
    if total == 0 or len(visited) < 2:
        return 0.0, 0.0
    gap = float(np.mean([(total - int(v.sum())) / total for v in visited]))
    pairs = []
    for i in range(len(visited)):
        for j in range(i + 1, len(visited)):
            either = int(np.logical_or(visited[i], visited[j]).sum())
            pairs.append(int(np.logical_xor(visited[i], visited[j]).sum()) / either if either else 0.0)
    return float(np.mean(pairs)), gap


def divergence_summary(series: list[tuple[float, float]]) -> dict[str, Any]:
    div = [d for d, _ in series] or [0.0]
    gap = [g for _, g in series] or [0.0]
    return {
        "divergence_mean": round(float(np.mean(div)), 4),
        "divergence_max": round(max(div), 4),
        "knowledge_gap_mean": round(float(np.mean(gap)), 4),
        "knowledge_gap_final": round(gap[-1], 4),
        "knowledge_gap_series": [round(g, 4) for g in gap],
    }


def relay_summary(relay: Relay[Any], end_step: int) -> dict[str, Any]:
    """The ``messages`` section of results: totals, per-link counts and timing, and every
    message's record (shared by the in-process runner and the ROS world node)."""
    return {
        "totals": relay.totals(),
        "links": relay.to_dict(end_step),
        "records": relay.records_to_dict(),
    }


def place(world: World, starts: Mapping[int, tuple[Cell, int] | None] | None) -> None:
    """Put the vehicles where an ingress left them (``None``: out of the mission)."""
    for vid, start in (starts or {}).items():
        if start is None:
            world.mark_lost(vid)
        else:
            world.states[vid] = VehicleState(vid, start[0], start[1])


def record_states(world: World, trajectories: list[list[list[int]]]) -> None:
    """Append every vehicle's current ``[x, y, heading_deg]`` (paper coordinates)."""
    for vid, state in world.states.items():
        trajectories[vid].append([*to_paper(state.cell), state.heading * 45])


def build_result(
    scenario: Scenario,
    name: str,
    world: World,
    trajectories: list[list[list[int]]],
    plan_seconds: list[float],
    with_bounds: bool,
    distributions: list[np.ndarray] | None,
    messages: dict[str, Any] | None,
) -> MissionResult:
    """The :class:`MissionResult` of a finished world (shared by the runners and the ROS
    world node). ``plan_seconds``: per-step planning (or step) times, seconds."""
    pub = scenario.public
    steps = max(world.found_step.values(), default=0) if world.all_found else pub.k_max
    targets = [
        {
            "id": t.peak,
            "priority": t.priority,
            "cell": to_paper(t.cell),
            "found_step": world.found_step.get(t.peak),
            "found_by": world.found_by.get(t.peak),
        }
        for t in scenario.truth.targets
    ]
    ms = np.array(plan_seconds) * 1e3 if plan_seconds else np.zeros(1)
    timing = {
        "planner_ms_per_step_mean": round(float(ms.mean()), 4),
        "planner_ms_per_step_p99": round(float(np.percentile(ms, 99)), 4),
        "planner_ms_per_vehicle_step_mean": round(float(ms.mean()) / len(pub.vehicles), 4),
    }
    return MissionResult(
        scenario=pub.name,
        seed=scenario.seed,
        algorithm=name,
        steps=steps,
        k_max=pub.k_max,
        all_found=world.all_found,
        credits=world.credits,
        max_credits=sum(t.priority for t in scenario.truth.targets),
        targets=targets,
        trajectories=trajectories,
        bounds=mission_bounds(scenario, distributions) if with_bounds else {},
        timing=timing,
        messages=messages,
    )
