"""In-process transit mission (seed 000 §4): offline Pareto reference paths, online
foraging refinement by Dubins cars, and a pop-up threat that appears in flight, is detected
only when a UAV comes within its detection range, enters what the team knows at once and
triggers a replan of the remaining paths.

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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uav_coop.comms.channels import CommsSpec
from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import Flyer, ForagingConfig, Reference, foraging_step
from uav_coop.planning.pareto import ParetoConfig, ParetoSolution, TransitProblem, pareto_paths
from uav_coop.planning.risk import FloatGrid, HostileArea, PopupArea, hazard_grid
from uav_coop.scenario import Scenario, TransitSpec
from uav_coop.sim.relay import Relay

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


def _sample(grid: FloatGrid, x: float, y: float) -> float:
    return float(grid[_cell(x, y, *grid.shape)])


def _cell(x: float, y: float, width: int, height: int) -> tuple[int, int]:
    return min(max(round(x), 0), width - 1), min(max(round(y), 0), height - 1)


def _paper(path: tuple[tuple[int, int], ...]) -> list[list[int]]:
    return [[x + 1, y + 1] for x, y in path]


def run_transit(
    scenario: Scenario,
    pareto: ParetoConfig | None = None,
    foraging: ForagingConfig | None = None,
    comms: CommsSpec | None = None,
    teammates: str | None = None,
) -> TransitResult:
    """Fly the scenario's transit phase. ``comms`` and ``teammates`` (naive, olfo) override
    the scenario's links and teammate policy. Deterministic: the channel draws and the
    sensing errors (if any) are seeded by the scenario's seed."""
    spec = scenario.transit
    if spec is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    pub = scenario.public
    width, height = pub.width, pub.height
    pareto = pareto or ParetoConfig()
    links = scenario.comms if comms is None else comms
    policy = scenario.teammates.policy if teammates is None else teammates
    if policy not in ("naive", "olfo"):
        raise ValueError(f"teammates must be naive or olfo, got {policy!r}")
    foraging = foraging or ForagingConfig(speed=spec.speed, min_turn_radius=spec.min_turn_radius)
    rng = np.random.default_rng([scenario.seed, 7])
    known = known_hazard(scenario)
    truth_base = hazard_grid(width, height, known_areas(spec)[0])
    event = spec.popup
    threat = (
        np.zeros((width, height))
        if event is None
        else hazard_grid(width, height, [HostileArea(event.centre, event.intensity, event.radius)])
    )

    t0 = time.perf_counter()
    plan = offline_plan(scenario, pareto)
    plan_s = time.perf_counter() - t0
    flyers = [
        Flyer(
            Pose(float(v.start[0]), float(v.start[1]), v.heading * math.pi / 4),
            Reference([(float(x), float(y)) for x, y in path]),
            (float(goal[0]), float(goal[1])),
        )
        for v, path, goal in zip(pub.vehicles, plan.paths, spec.goals, strict=True)
    ]
    n = len(flyers)
    arrival: list[int | None] = [None] * n
    for k, f in enumerate(flyers):  # a UAV that starts at its goal has arrived
        if math.dist((f.pose.x, f.pose.y), f.goal) <= foraging.arrival_radius:
            f.arrived, arrival[k] = True, 0
    station = scenario.ground
    relay: Relay[Any] | None = None
    if not links.perfect or station is not None:
        relay = Relay(links, scenario.seed, n, None if station is None else station.comms)
    ground_id = relay.ground_id if relay is not None else None
    # What each UAV knows of the hazard (it differs between UAVs only with a station), and
    # the station's side.
    knows = [known for _ in range(n)]
    told = [False] * n  # UAV k knows of the pop-up threat
    revision = [0] * n  # the plan revision UAV k flies
    adopted: list[int | None] = [None] * n  # when UAV k took the replan
    station_heard: dict[int, tuple[int, Pose, bool]] = {k: (0, f.pose, False) for k, f in enumerate(flyers)}
    station_plan: tuple[int, dict[int, tuple[tuple[int, int], ...]]] | None = None  # (revision, paths)
    station_replan_step: int | None = None
    # heard[i][j]: the newest (step, pose, arrived) UAV i has of UAV j; at first the public start
    heard = [[(0, f.pose, False) for f in flyers] for _ in range(n)]
    exposure = [0.0] * n
    flown = [0.0] * n
    tracks: list[list[Pose]] = [[f.pose] for f in flyers]
    closest = math.inf
    detected_step: int | None = None
    detected_by: int | None = None
    replanned: ParetoSolution | None = None
    replan_ms = 0.0
    closest_to_threat_after = math.inf
    step = 0
    for step in range(1, spec.max_steps + 1):
        active = event is not None and step >= event.step
        if active and event is not None:
            for k, f in enumerate(flyers):
                if told[k] or f.arrived or math.dist((f.pose.x, f.pose.y), event.centre) > event.detect_range:
                    continue
                if detected_step is None:
                    detected_step, detected_by = step, k
                if station is None:  # no station: the news is everybody's at once
                    told = [True] * n
                    known = known + threat
                    knows = [known for _ in range(n)]
                    t1 = time.perf_counter()
                    replanned = _replan(flyers, known, scenario, pareto)
                    replan_ms = 1e3 * (time.perf_counter() - t1)
                    adopted = [step] * n
                    break
                told[k] = True  # J_k takes it at once
                knows[k] = knows[k] + threat
        views = None
        if relay is not None:
            # each UAV radios its pose (and whether it knows of the threat) of the step
            # before it moves; the station sends its current plan; the relay drops and
            # delays by the channel models
            positions = {k: (round(f.pose.x), round(f.pose.y)) for k, f in enumerate(flyers)}
            if station is not None and ground_id is not None:
                positions[ground_id] = station.cell
            for k, f in enumerate(flyers):
                relay.offer(k, step, positions, relay.nodes, ("pose", k, step, f.pose, f.arrived, told[k]), seq=step)
            if station_plan is not None and ground_id is not None:
                relay.offer(ground_id, step, positions, range(n), ("plan", *station_plan), seq=step)
            for receiver, got in sorted(relay.collect(step).items()):
                for message in got:
                    if message[0] == "plan":
                        _, rev, paths = message
                        if rev > revision[receiver] and receiver in paths and not flyers[receiver].arrived:
                            revision[receiver] = rev
                            adopted[receiver] = step
                            _adopt(flyers[receiver], paths[receiver])
                            if not told[receiver]:
                                told[receiver] = True
                                knows[receiver] = knows[receiver] + threat
                        continue
                    _, sender, sent, pose, done, knows_threat = message
                    if receiver == ground_id:
                        if sent > station_heard[sender][0]:
                            station_heard[sender] = (sent, pose, done)
                        if knows_threat and station_plan is None:
                            t1 = time.perf_counter()
                            poses = {k: (p.x, p.y) for k, (_, p, done) in station_heard.items() if not done}
                            replanned = _plan_from(poses, known + threat, scenario, pareto)
                            replan_ms = 1e3 * (time.perf_counter() - t1)
                            station_plan = (1, dict(zip(sorted(poses), replanned.paths, strict=True)))
                            station_replan_step = step
                    elif sent > heard[receiver][sender][0]:
                        heard[receiver][sender] = (sent, pose, done)
            if not links.perfect:
                views = _views(flyers, heard, step, policy, foraging.speed)
        foraging_step(flyers, known, foraging, rng, views, None if station is None else knows)
        truth = truth_base + threat if active else truth_base
        for k, f in enumerate(flyers):
            if arrival[k] is not None:
                continue
            previous = tracks[k][-1]
            tracks[k].append(f.pose)
            ds = math.hypot(f.pose.x - previous.x, f.pose.y - previous.y)
            flown[k] += ds
            exposure[k] += ds * 0.5 * (_sample(truth, previous.x, previous.y) + _sample(truth, f.pose.x, f.pose.y))
            if detected_step is not None and event is not None:
                closest_to_threat_after = min(closest_to_threat_after, math.dist((f.pose.x, f.pose.y), event.centre))
            if f.arrived:
                arrival[k] = step
        flying = [f for k, f in enumerate(flyers) if arrival[k] is None or arrival[k] == step]
        for a in range(len(flying)):
            for b in range(a + 1, len(flying)):
                closest = min(
                    closest, math.dist((flying[a].pose.x, flying[a].pose.y), (flying[b].pose.x, flying[b].pose.y))
                )
        if all(f.arrived for f in flyers):
            break
    limit = foraging.max_turn + 1e-9
    violations = sum(
        1
        for track in tracks
        for p, q in itertools.pairwise(track)
        if abs(math.remainder(q.theta - p.theta, 2 * math.pi)) > limit
    )
    popup: dict[str, Any] = {"scheduled": event is not None}
    if event is not None:
        popup.update(
            {
                "appears_step": event.step,
                "centre": [event.centre[0] + 1, event.centre[1] + 1],
                "radius": event.radius,
                "detected_step": detected_step,
                "detected_by": detected_by,
                "detection_latency_steps": None if detected_step is None else detected_step - event.step,
                "closest_after_detection": None if detected_step is None else round(closest_to_threat_after, 3),
                "avoided": detected_step is not None and closest_to_threat_after > event.radius,
                "replanned_step": detected_step if station is None else station_replan_step,
                "adopted_step": adopted,
            }
        )
    return TransitResult(
        steps=step,
        arrived=[f.arrived for f in flyers],
        arrival_step=arrival,
        survival=[math.exp(-e) for e in exposure],
        path_length=flown,
        min_separation=closest if math.isfinite(closest) else 0.0,
        turn_violations=violations,
        popup=popup,
        teammates=policy,
        messages={"sent": 0, "delivered": 0} if relay is None else _message_totals(relay),
        reference_paths=[_paper(p) for p in plan.paths],
        replanned_paths=None if replanned is None else [_paper(p) for p in replanned.paths],
        trajectories=[[[p.x + 1, p.y + 1, round(math.degrees(p.theta), 3)] for p in t] for t in tracks],
        timing={"offline_plan_s": round(plan_s, 4), "replan_ms": round(replan_ms, 3)},
    )


def _views(
    flyers: list[Flyer], heard: list[list[tuple[int, Pose, bool]]], step: int, policy: str, speed: float
) -> list[list[Flyer]]:
    """Each UAV's picture of the team at ``step``: the last received pose (naive) or it
    flown on straight at ``speed`` for the steps since, at most OLFO_MAX_STEPS (olfo)."""
    out = []
    for i in range(len(flyers)):
        row = []
        for j, f in enumerate(flyers):
            sent, pose, done = heard[i][j]
            if policy == "olfo" and not done:
                ahead = speed * min(step - sent, OLFO_MAX_STEPS)
                pose = Pose(pose.x + ahead * math.cos(pose.theta), pose.y + ahead * math.sin(pose.theta), pose.theta)
            row.append(Flyer(pose, f.reference, f.goal, arrived=done))
        out.append(row)
    return out


def _message_totals(relay: Relay[Any]) -> dict[str, int]:
    totals = relay.totals()
    return {k: int(v) for k, v in totals.items()}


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


def _adopt(flyer: Flyer, path: tuple[tuple[int, int], ...]) -> None:
    """Fly a new reference from where the UAV is (the station planned from an older pose)."""
    flyer.reference = Reference([(flyer.pose.x, flyer.pose.y), *((float(x), float(y)) for x, y in path[1:])])
    flyer.progress = 0.0


def _replan(flyers: list[Flyer], known: FloatGrid, scenario: Scenario, pareto: ParetoConfig) -> ParetoSolution:
    """New reference paths from where the UAVs are to their goals on what is known now (the
    arrived ones keep theirs). Every UAV's reference is replaced and its progress restarts."""
    poses = {k: (f.pose.x, f.pose.y) for k, f in enumerate(flyers) if not f.arrived}
    solution = _plan_from(poses, known, scenario, pareto)
    for k, path in zip(sorted(poses), solution.paths, strict=True):
        _adopt(flyers[k], path)
    return solution
