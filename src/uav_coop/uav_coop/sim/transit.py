"""The transit phase (seed 000 §4): offline Pareto reference paths, online foraging
refinement by Dubins cars, and a pop-up threat that appears in flight, is detected only
when a UAV comes within its detection range, enters what the team knows and triggers a
replan of the remaining paths.

Three parts, shared by the in-process runner :func:`run_transit` and the ROS nodes:
:class:`TransitWorld` (the truth; the world node), :class:`TransitAgent` (one UAV; the UAV
node) and :class:`TransitStation` (the replan; the ground node). Each UAV flies its
reference path smoothed into a Dubins-feasible curve (:mod:`uav_coop.planning.smoothing`).

The UAVs plan on what they know: the known hostile areas plus the pop-up areas' expected
hazard, and the pop-up threat once detected. They survive by the truth: the hostile areas
plus the threat from the step it appears.

Teammates: each UAV radios its pose every step through the scenario's channel models
(:class:`uav_coop.sim.relay.Relay`); in the foraging sums a UAV uses, for each teammate,
its last received pose (naive) or that pose flown on at constant speed and heading for
the steps since (OLFO's constant-velocity prediction, at most ``OLFO_MAX_STEPS``).

The pop-up threat, once detected: without a ground station (scenario ``ground:``) it is
known to all at once and every reference is replanned at once. With a station, the news
travels: the detecting UAV knows it at once (its J_i takes it), every UAV reports its pose
and what it knows to the station over its uplink, the station replans from the poses it
has when the first report of the threat reaches it, and from the next step on it sends the
current plan to every UAV in each packet (lost packets are made good by the next ones); a
UAV that receives a newer plan takes its own path and the threat. All over the links'
channel models.

Cells 0-based inside; results in the paper's 1-based coordinates, headings in degrees.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import (
    Flyer,
    ForagingConfig,
    Gradient,
    Reference,
    advance_progress,
    dubins_move,
    foraging_controls,
    gradient_grids,
    turn_toward,
)
from uav_coop.planning.pareto import (
    ParetoConfig,
    ParetoSolution,
    TransitProblem,
    lambda_sweep,
    pareto_front,
    pareto_paths,
)
from uav_coop.planning.risk import FloatGrid, HostileArea, PopupArea, hazard_grid
from uav_coop.planning.smoothing import SmoothingConfig, smooth_path
from uav_coop.scenario import Scenario, TransitSpec
from uav_coop.search.kinematics import Cell
from uav_coop.sim.radio import PlanUpdate, Threat, TransitReport

#: OLFO's constant-velocity prediction runs at most this many steps past the last report.
OLFO_MAX_STEPS = 20


@dataclass
class TransitResult:
    """Outcome of one transit; :meth:`to_dict` is its part of ``results.json``."""

    steps: int
    arrived: list[bool]
    arrival_step: list[int | None]
    survival: list[float]
    path_length: list[float]
    min_separation: float
    turn_violations: int
    popup: dict[str, Any]
    teammates: str
    messages: dict[str, int]
    reference_paths: list[list[list[int]]]
    replanned_paths: list[list[list[int]]] | None
    trajectories: list[list[list[float]]]
    timing: dict[str, float] = field(default_factory=dict)

    @property
    def team_survival(self) -> float:
        return float(np.prod(self.survival))

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> TransitResult:
        """The inverse of :meth:`to_dict` (for plotting a results file)."""
        return cls(**{k: v for k, v in doc.items() if k != "team_survival"})

    def to_dict(self) -> dict[str, Any]:
        return {
            "steps": self.steps,
            "arrived": self.arrived,
            "arrival_step": self.arrival_step,
            "survival": [round(s, 6) for s in self.survival],
            "team_survival": round(self.team_survival, 6),
            "path_length": [round(x, 3) for x in self.path_length],
            "min_separation": round(self.min_separation, 3),
            "turn_violations": self.turn_violations,
            "popup": self.popup,
            "teammates": self.teammates,
            "messages": self.messages,
            "reference_paths": self.reference_paths,
            "replanned_paths": self.replanned_paths,
            "trajectories": self.trajectories,
            "timing": self.timing,
        }


def known_areas(spec: TransitSpec) -> tuple[list[HostileArea], list[PopupArea]]:
    hostile = [HostileArea(c, i, r) for c, i, r in spec.hostile]
    popups = [PopupArea(c, p, i, r) for c, p, i, r in spec.popup_areas]
    return hostile, popups


def known_hazard(scenario: Scenario) -> FloatGrid:
    """The hazard known before take-off: the hostile areas plus the pop-up areas' expected
    hazard, shape (width, height)."""
    spec = scenario.transit
    if spec is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    hostile, popups = known_areas(spec)
    return hazard_grid(scenario.public.width, scenario.public.height, hostile, popups)


def offline_plan(scenario: Scenario, pareto: ParetoConfig | None = None) -> ParetoSolution:
    """Eq. 1 on what is known before take-off: the reference paths from the vehicles' starts
    to their goals (the ground station's plan, revision 0)."""
    poses = {k: (float(v.start[0]), float(v.start[1])) for k, v in enumerate(scenario.public.vehicles)}
    return _plan_from(poses, known_hazard(scenario), scenario, pareto or ParetoConfig())


def pareto_set(scenario: Scenario, count: int, pareto: ParetoConfig | None = None) -> tuple[list[ParetoSolution], int]:
    """The Pareto set of the offline plan: eq. 1 for the scenario's λ and ``count - 1``
    more (:func:`uav_coop.planning.pareto.lambda_sweep`, seeded by the scenario's seed) on
    what is known before take-off; returns the non-dominated solutions and the number of λ
    vectors solved."""
    spec = scenario.transit
    if spec is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    n = len(scenario.public.vehicles)
    lambdas = [spec.lambdas, *(lam for lam in lambda_sweep(n, count, scenario.seed) if lam != spec.lambdas)][:count]
    starts = tuple(v.start for v in scenario.public.vehicles)
    problem = TransitProblem(known_hazard(scenario), starts, spec.goals)
    front, _ = pareto_front(problem, lambdas, pareto)
    return front, len(lambdas)


def _sample(grid: FloatGrid, x: float, y: float) -> float:
    return float(grid[_cell(x, y, *grid.shape)])


def _cell(x: float, y: float, width: int, height: int) -> tuple[int, int]:
    return min(max(round(x), 0), width - 1), min(max(round(y), 0), height - 1)


def _paper(path: Sequence[Cell]) -> list[list[int]]:
    return [[x + 1, y + 1] for x, y in path]


def wire_pose(pose: Pose) -> Pose:
    """A pose as it arrives over ROS: messages carry 1-based cells, so x and y go through
    ``+ 1`` and ``- 1``, which rounds their last bit. The in-process runner hands the UAVs
    their poses through the same rounding, so that both systems fly the same flight bit for
    bit (on the grid, x ≥ 0, the round trip is idempotent: ``fl(x + 1) - 1`` is exact)."""
    return Pose((pose.x + 1.0) - 1.0, (pose.y + 1.0) - 1.0, pose.theta)


def popup_threat(spec: TransitSpec) -> Threat | None:
    event = spec.popup
    return None if event is None else Threat(event.centre, event.intensity, event.radius)


def start_pose(scenario: Scenario, uav_id: int) -> Pose:
    v = scenario.public.vehicles[uav_id]
    return Pose(float(v.start[0]), float(v.start[1]), v.heading * math.pi / 4)


class TransitWorld:
    """The truth of the transit phase: every UAV's pose, the Dubins-car kinematics, the
    pop-up threat's sensing, survival by the true hazard (the hostile areas plus the threat
    from the step it appears) and the metrics. Shared by :func:`run_transit` and the ROS
    world node. Steps are numbered from 1; step k flies from the poses :meth:`sense` sees."""

    def __init__(self, scenario: Scenario, config: ForagingConfig) -> None:
        spec = scenario.transit
        if spec is None:
            raise ValueError(f"scenario {scenario.name} has no transit: section")
        self.spec = spec
        self.config = config
        pub = scenario.public
        self.n = len(pub.vehicles)
        self.poses = [start_pose(scenario, k) for k in range(self.n)]
        self.goals = [(float(g[0]), float(g[1])) for g in spec.goals]
        self.arrived = [
            math.dist((p.x, p.y), g) <= config.arrival_radius for p, g in zip(self.poses, self.goals, strict=True)
        ]
        self.arrival: list[int | None] = [0 if a else None for a in self.arrived]
        self.threat = popup_threat(spec)
        base = hazard_grid(pub.width, pub.height, known_areas(spec)[0])
        self._truth_before = base
        self._truth_after = base if self.threat is None else base + self.threat.grid(pub.width, pub.height)
        self.step = 1
        self.exposure = [0.0] * self.n
        self.flown = [0.0] * self.n
        self.tracks: list[list[Pose]] = [[p] for p in self.poses]
        self.closest = math.inf
        self.detected_step: int | None = None
        self.detected_by: int | None = None
        self.closest_to_threat_after = math.inf
        self.clamped_turns = 0
        self.knew_step: list[int | None] = [None] * self.n  # first step UAV k radioed the threat
        self.lost: set[int] = set()

    def mark_lost(self, uav: int) -> None:
        """Take a UAV out of the mission (its process stopped answering): like the search's
        world, it neither moves nor senses from now on, and it will not search."""
        self.lost.add(uav)

    @property
    def done(self) -> bool:
        """Every UAV has arrived or is lost, or the transit's time is up."""
        return all(a or k in self.lost for k, a in enumerate(self.arrived)) or self.step > self.spec.max_steps

    @property
    def popup_active(self) -> bool:
        event = self.spec.popup
        return event is not None and self.step >= event.step

    def sense(self) -> list[Threat | None]:
        """Each UAV's threat sensor at the start of the step: the pop-up threat if it has
        appeared and the UAV, still flying, is within its detection range."""
        event = self.spec.popup
        out: list[Threat | None] = []
        for k, pose in enumerate(self.poses):
            near = (
                self.popup_active
                and event is not None
                and not self.arrived[k]
                and k not in self.lost
                and math.dist((pose.x, pose.y), event.centre) <= event.detect_range
            )
            if near and self.detected_step is None:
                self.detected_step, self.detected_by = self.step, k
            out.append(self.threat if near else None)
        return out

    def advance(self, turns: Mapping[int, float]) -> None:
        """Fly every UAV still flying one step: the Dubins car turns by its commanded turn
        (none: straight on; beyond the limit: saturated and counted in ``clamped_turns``),
        then survival, arrival and separation. Lost UAVs stay where they are."""
        limit = self.config.max_turn
        truth = self._truth_after if self.popup_active else self._truth_before
        for k in range(self.n):
            if self.arrival[k] is not None or k in self.lost:
                continue
            turn = float(turns.get(k, 0.0))
            if not math.isfinite(turn) or abs(turn) > limit:
                self.clamped_turns += 1
                turn = 0.0 if not math.isfinite(turn) else max(-limit, min(limit, turn))
            previous = self.poses[k]
            pose = dubins_move(previous, turn, self.config.speed)
            self.poses[k] = pose
            self.tracks[k].append(pose)
            ds = math.hypot(pose.x - previous.x, pose.y - previous.y)
            self.flown[k] += ds
            self.exposure[k] += ds * 0.5 * (_sample(truth, previous.x, previous.y) + _sample(truth, pose.x, pose.y))
            if self.detected_step is not None and self.spec.popup is not None:
                self.closest_to_threat_after = min(
                    self.closest_to_threat_after, math.dist((pose.x, pose.y), self.spec.popup.centre)
                )
            if math.dist((pose.x, pose.y), self.goals[k]) <= self.config.arrival_radius:
                self.arrived[k] = True
                self.arrival[k] = self.step
        flying = [
            self.poses[k]
            for k in range(self.n)
            if (self.arrival[k] is None or self.arrival[k] == self.step) and k not in self.lost
        ]
        for a in range(len(flying)):
            for b in range(a + 1, len(flying)):
                self.closest = min(self.closest, math.dist((flying[a].x, flying[a].y), (flying[b].x, flying[b].y)))
        self.step += 1

    def radioed(self, uav: int, step: int, knows_threat: bool) -> None:
        """UAV ``uav``'s report of ``step`` says whether it knows of the pop-up threat (the
        world sees every report, whatever the links then do with it)."""
        if knows_threat and self.knew_step[uav] is None:
            self.knew_step[uav] = step

    def positions(self) -> dict[int, Cell]:
        """Every UAV's cell, for the relay's range models."""
        return {k: (round(p.x), round(p.y)) for k, p in enumerate(self.poses)}

    def turn_violations(self) -> int:
        limit = self.config.max_turn + 1e-9
        return sum(
            1
            for track in self.tracks
            for p, q in itertools.pairwise(track)
            if abs(math.remainder(q.theta - p.theta, 2 * math.pi)) > limit
        )

    def search_start(self, k: int) -> tuple[Cell, int] | None:
        """Where UAV k starts the search after an ingress: its goal cell and its final
        heading in 45° units (``None``: it did not arrive)."""
        if not self.arrived[k] or k in self.lost:
            return None
        goal = self.spec.goals[k]
        return goal, round(self.poses[k].theta / (math.pi / 4)) % 8


class TransitAgent:
    """One UAV's side of the transit phase: its reference path, what it has heard of its
    teammates, the hazard it knows (the known areas, plus the pop-up threat once sensed or
    learned from a plan), and the foraging model (eq. 2–3) that turns all that into the
    Dubins car's turn. Shared by :func:`run_transit` and the ROS UAV node.

    Teammates between reports: the last received pose (naive) or that pose flown on at
    constant speed and heading for the steps since, at most ``OLFO_MAX_STEPS`` (olfo)."""

    def __init__(
        self,
        uav_id: int,
        scenario: Scenario,
        reference: Sequence[Cell],
        config: ForagingConfig,
        policy: str,
        known: FloatGrid | None = None,
        seed: int | None = None,
        smoothing: SmoothingConfig | None = None,
    ) -> None:
        spec = scenario.transit
        if spec is None:
            raise ValueError(f"scenario {scenario.name} has no transit: section")
        if policy not in ("naive", "olfo"):
            raise ValueError(f"teammates must be naive or olfo, got {policy!r}")
        n = len(scenario.public.vehicles)
        if not 0 <= uav_id < n:
            raise ValueError(f"uav_id {uav_id} is not a vehicle of scenario {scenario.name} (0..{n - 1})")
        self.uav_id = uav_id
        self.config = config
        self.policy = policy
        self.width, self.height = scenario.public.width, scenario.public.height
        self.smoothing = smoothing
        goal = spec.goals[uav_id]
        pose = start_pose(scenario, uav_id)
        self.flyer = Flyer(pose, self._reference(reference, pose), (float(goal[0]), float(goal[1])))
        self.knows = known_hazard(scenario) if known is None else known
        self._gradient: Gradient | None = None
        self.rng = np.random.default_rng([scenario.seed if seed is None else seed, 7, uav_id])
        # heard[j]: the newest (sent step, pose, arrived) of teammate j; at first its public start
        self.heard = [(0, start_pose(scenario, j), False) for j in range(n)]
        self.threat: Threat | None = None
        self.revision = 0
        self.adopted: int | None = None
        self.step = 0
        self._flying = False  # it was flying when it last observed: the world has moved it since

    @property
    def told(self) -> bool:
        return self.threat is not None

    def observe(self, step: int, pose: Pose, arrived: bool, sensed: Threat | None) -> TransitReport:
        """The world's observation at the start of ``step``: own pose, arrival, threat sensor.
        Returns what the UAV radios this step."""
        f = self.flyer
        f.pose = pose
        if self._flying:
            advance_progress(f, self.config)
        f.arrived = arrived
        self._flying = not arrived
        self.step = step
        if sensed is not None and not self.told:
            self.learn(sensed)  # J_i takes it at once
        return TransitReport(self.uav_id, step, pose, arrived, self.threat)

    def learn(self, threat: Threat) -> None:
        if self.told:
            return
        self.threat = threat
        self.knows = self.knows + threat.grid(self.width, self.height)
        self._gradient = None

    def receive(self, report: TransitReport) -> None:
        if report.sender != self.uav_id and report.step > self.heard[report.sender][0]:
            self.heard[report.sender] = (report.step, report.pose, report.arrived)

    def receive_plan(self, update: PlanUpdate, step: int) -> None:
        """A plan from the station: a newer revision replaces the reference (from where the
        UAV is now) and teaches the threats it avoids. A broadcast (no station: news every UAV
        has at once) teaches every UAV the threats and gives each one still flying its path."""
        if update.broadcast:
            for threat in update.threats:
                self.learn(threat)
            if self.uav_id in update.paths and not self.flyer.arrived:
                self.adopt(update.paths[self.uav_id], step)
            self.adopted = step
            return
        if update.revision <= self.revision or self.uav_id not in update.paths or self.flyer.arrived:
            return
        self.adopt(update.paths[self.uav_id], step)
        self.revision = update.revision
        for threat in update.threats:
            self.learn(threat)

    def _reference(self, path: Sequence[Cell], pose: Pose) -> Reference:
        """The path from where the UAV is (its first cell replaced by the pose), smoothed
        into a Dubins-feasible curve from the UAV's pose if ``smoothing`` is set."""
        if self.smoothing is not None:
            return Reference([(p.x, p.y) for p in smooth_path(path, pose, self.smoothing)])
        return Reference([(pose.x, pose.y), *((float(x), float(y)) for x, y in path[1:])])

    def adopt(self, path: Sequence[Cell], step: int) -> None:
        """Fly a new reference from where the UAV is. It was planned from an older pose (the
        one the station heard), so the UAV joins it at its cell nearest to the UAV, not at
        its start: a path that starts behind the UAV would turn it back."""
        f = self.flyer
        gaps = [math.dist((f.pose.x, f.pose.y), cell) for cell in path]
        f.reference = self._reference(path[gaps.index(min(gaps)) :], f.pose)
        f.progress = 0.0
        self.adopted = step

    def team(self) -> list[Flyer]:
        """The UAV's picture of the team now: itself, and each teammate as heard (naive) or
        predicted (olfo)."""
        out = []
        for j, (sent, pose, done) in enumerate(self.heard):
            if j == self.uav_id:
                out.append(self.flyer)
                continue
            if self.policy == "olfo" and not done:
                ahead = self.config.speed * min(self.step - sent, OLFO_MAX_STEPS)
                pose = Pose(pose.x + ahead * math.cos(pose.theta), pose.y + ahead * math.sin(pose.theta), pose.theta)
            out.append(Flyer(pose, self.flyer.reference, self.flyer.goal, arrived=done))
        return out

    def decide(self) -> float:
        """This step's turn (rad), within the Dubins limit; 0 once arrived."""
        if self.flyer.arrived:
            return 0.0
        if self._gradient is None:
            self._gradient = gradient_grids(self.knows)
        controls = foraging_controls(self.team(), self.knows, self.config, self.rng, self._gradient, only=self.uav_id)
        return turn_toward(self.flyer, controls[self.uav_id], self.config)


class TransitStation:
    """The ground station's side of the transit phase: the newest pose it heard of each UAV
    and, at the first report of a pop-up threat, the replan (eq. 1 on the known hazard plus
    the threat, from the poses it has) that it then radios in every packet."""

    def __init__(self, scenario: Scenario, pareto: ParetoConfig, known: FloatGrid | None = None) -> None:
        self.scenario = scenario
        self.pareto = pareto
        self.known = known_hazard(scenario) if known is None else known
        n = len(scenario.public.vehicles)
        self.heard = {k: (0, start_pose(scenario, k), False) for k in range(n)}
        self.plan: PlanUpdate | None = None
        self.replan_ms = 0.0

    def receive(self, report: TransitReport, step: int) -> PlanUpdate | None:
        """One UAV report heard at ``step``; returns the new plan if this report made it."""
        if report.step > self.heard[report.sender][0]:
            self.heard[report.sender] = (report.step, report.pose, report.arrived)
        if report.threat is None or self.plan is not None:
            return None
        poses = {k: (p.x, p.y) for k, (_, p, done) in self.heard.items() if not done}
        if not poses:
            return None
        t0 = time.perf_counter()
        width, height = self.known.shape
        solution = _plan_from(poses, self.known + report.threat.grid(width, height), self.scenario, self.pareto)
        self.replan_ms = 1e3 * (time.perf_counter() - t0)
        paths = dict(zip(sorted(poses), solution.paths, strict=True))
        self.plan = PlanUpdate(1, paths, (report.threat,), solution, step)
        return self.plan


def transit_foraging(spec: TransitSpec) -> ForagingConfig:
    """The foraging gains (the scenario's ``transit.foraging``, defaults otherwise) with the
    scenario's Dubins limits. The arrival radius is at least the minimum turn radius unless
    the scenario sets it: a Dubins car that steers at a point it cannot turn onto circles it
    at about that radius, and a smaller arrival radius would leave it circling for good."""
    gains: dict[str, Any] = dict(spec.foraging)
    gains.setdefault("arrival_radius", max(ForagingConfig.arrival_radius, spec.min_turn_radius))
    return ForagingConfig(speed=spec.speed, min_turn_radius=spec.min_turn_radius, **gains)


def transit_smoothing(spec: TransitSpec) -> SmoothingConfig:
    """Reference smoothing for the scenario's minimum turn radius."""
    return SmoothingConfig(radius=spec.min_turn_radius)


def transit_result(
    world: TransitWorld,
    plan: ParetoSolution,
    replanned: Sequence[Sequence[Cell]] | None,
    adopted: list[int | None],
    station_replan_step: int | None,
    policy: str,
    messages: dict[str, int],
    timing: dict[str, float],
) -> TransitResult:
    """The :class:`TransitResult` of a finished :class:`TransitWorld` (shared by
    :func:`run_transit` and the ROS world node)."""
    event = world.spec.popup
    popup: dict[str, Any] = {"scheduled": event is not None}
    detected = world.detected_step
    if event is not None:
        popup.update(
            {
                "appears_step": event.step,
                "centre": [event.centre[0] + 1, event.centre[1] + 1],
                "radius": event.radius,
                "detected_step": detected,
                "detected_by": world.detected_by,
                "detection_latency_steps": None if detected is None else detected - event.step,
                "closest_after_detection": None if detected is None else round(world.closest_to_threat_after, 3),
                "avoided": detected is not None and world.closest_to_threat_after > event.radius,
                "knew_step": list(world.knew_step),
                "avoidance_latency_steps": [
                    None if detected is None or k is None else k - detected for k in world.knew_step
                ],
                "replanned_step": station_replan_step
                if station_replan_step is not None
                else (detected if replanned is not None else None),
                "adopted_step": adopted,
            }
        )
    return TransitResult(
        steps=world.step - 1,
        arrived=list(world.arrived),
        arrival_step=list(world.arrival),
        survival=[math.exp(-e) for e in world.exposure],
        path_length=list(world.flown),
        min_separation=world.closest if math.isfinite(world.closest) else 0.0,
        turn_violations=world.turn_violations(),
        popup=popup,
        teammates=policy,
        messages=messages,
        reference_paths=[_paper(p) for p in plan.paths],
        replanned_paths=None if replanned is None else [_paper(p) for p in replanned],
        trajectories=[[[p.x + 1, p.y + 1, round(math.degrees(p.theta), 3)] for p in t] for t in world.tracks],
        timing=timing,
    )


def _plan_from(
    poses: dict[int, tuple[float, float]], known: FloatGrid, scenario: Scenario, pareto: ParetoConfig
) -> ParetoSolution:
    """Eq. 1 for the UAVs in ``poses`` (id → position, cells), from the cells they are in to
    their goals, on ``known``; the solution's paths come in id order."""
    spec = scenario.transit
    assert spec is not None
    flying = sorted(poses)
    width, height = known.shape
    starts = tuple(_cell(*poses[k], width, height) for k in flying)
    goals = tuple(spec.goals[k] for k in flying)
    lambdas = tuple(spec.lambdas[k] for k in flying)
    return pareto_paths(TransitProblem(known, starts, goals), lambdas, pareto)
