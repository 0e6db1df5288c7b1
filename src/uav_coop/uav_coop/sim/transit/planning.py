"""What the transit's parts share: the hazard known before take-off, the offline plan (eq. 1)
and its replans, the Pareto set, the foraging and smoothing configurations of a scenario, and
the poses as the wire carries them."""

from __future__ import annotations

import math
from typing import Any

from uav_coop.model import Scenario, TransitSpec
from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import (
    ForagingConfig,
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
from uav_coop.planning.smoothing import SmoothingConfig
from uav_coop.sim.radio import Threat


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
    return plan_from(poses, known_hazard(scenario), scenario, pareto or ParetoConfig())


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


def sample(grid: FloatGrid, x: float, y: float) -> float:
    return float(grid[cell_of(x, y, *grid.shape)])


def cell_of(x: float, y: float, width: int, height: int) -> tuple[int, int]:
    return min(max(round(x), 0), width - 1), min(max(round(y), 0), height - 1)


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


def plan_from(
    poses: dict[int, tuple[float, float]], known: FloatGrid, scenario: Scenario, pareto: ParetoConfig
) -> ParetoSolution:
    """Eq. 1 for the UAVs in ``poses`` (id → position, cells), from the cells they are in to
    their goals, on ``known``; the solution's paths come in id order."""
    spec = scenario.transit
    assert spec is not None
    flying = sorted(poses)
    width, height = known.shape
    starts = tuple(cell_of(*poses[k], width, height) for k in flying)
    goals = tuple(spec.goals[k] for k in flying)
    lambdas = tuple(spec.lambdas[k] for k in flying)
    return pareto_paths(TransitProblem(known, starts, goals), lambdas, pareto)
