"""Ingress then search: a scenario with a ``transit:`` section is one mission in two
phases. The UAVs first cross to the search area along the ground station's Pareto
reference paths (seed 000 §4, :func:`uav_coop.sim.transit.run_transit`), then search it
for the targets (seed 001, :func:`uav_coop.sim.runner.run_mission` with one agent per UAV).

The search starts where the transit ended: every UAV that arrived starts at its transit
goal's cell (the ingress point) with its final heading rounded to the nearest 45°. A UAV
that did not arrive within ``transit.max_steps`` takes no part in the search. What the
UAVs may know of each other before the search (the public part) is the ingress points and
the scenario's headings: their first reports tell the rest.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from uav_coop.estimation.teammates import TeammateModel
from uav_coop.scenario import Scenario
from uav_coop.search.kinematics import Cell
from uav_coop.sim.runner import MissionResult, run_mission
from uav_coop.sim.transit import TransitWorld, run_transit


def search_scenario(scenario: Scenario) -> Scenario:
    """The search phase of an ingress mission: the public starts are the transit goals
    (the ingress points), with the scenario's headings; no transit section."""
    spec = scenario.transit
    if spec is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    pub = scenario.public
    vehicles = tuple(replace(v, start=goal) for v, goal in zip(pub.vehicles, spec.goals, strict=True))
    return replace(scenario, public=replace(pub, vehicles=vehicles), transit=None)


def search_starts(world: TransitWorld) -> dict[int, tuple[Cell, int] | None]:
    """Where each UAV starts the search in the truth (``None``: it did not arrive)."""
    return {k: world.search_start(k) for k in range(world.n)}


def run_ingress(
    scenario: Scenario,
    algorithm: str | None = None,
    planner_options: dict[str, Any] | None = None,
    *,
    with_bounds: bool = True,
    teammates: TeammateModel | None = None,
) -> MissionResult:
    """Fly the transit phase, then search from where it ended. The result is the search's
    :class:`MissionResult` (steps count from the search's step 0) with the transit's
    outcome under ``transit``."""
    model = scenario.teammates if teammates is None else teammates
    worlds: list[TransitWorld] = []
    transit = run_transit(scenario, teammates=model.policy, world_out=worlds)
    result = run_mission(
        search_scenario(scenario),
        algorithm,
        planner_options,
        with_bounds=with_bounds,
        mode="agents",
        teammates=model,
        starts=search_starts(worlds[0]),
    )
    result.transit = transit.to_dict()
    return result
