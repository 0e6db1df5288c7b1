"""The scenario's frozen data types: what a mission is made of, split into what everyone may
know (:class:`PublicInfo`) and what only the world and the bounds read (:class:`Truth`).

Cells are 0-based inside the library; :func:`to_paper` gives the paper's 1-based ``[x, y]``.
The YAML loader and checker that builds these is :mod:`uav_coop.scenario`, beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from uav_coop.comms.channels import CommsSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import Peak

#: How the ground station repeats (:class:`uav_coop.sim.ground.GroundStation`); scenario
#: ``ground.repeat``.
REPEAT_POLICIES = ("freshest", "once")


@dataclass(frozen=True)
class VehicleSpec:
    start: Cell  # 0-based
    heading: int  # 0..7, 45° units


@dataclass(frozen=True)
class TargetSpec:
    cell: Cell  # 0-based
    priority: int  # mission credits for finding it (seed 001: 3/2/1)
    peak: int  # index of the prior peak this target belongs to (ideal map flattening)


@dataclass(frozen=True)
class PublicInfo:
    """What every vehicle may know before the mission: grid, prior map, team, horizon."""

    name: str
    width: int
    height: int
    k_max: int
    peaks: tuple[Peak, ...]
    vehicles: tuple[VehicleSpec, ...]
    n_targets: int
    target_priorities: tuple[int, ...]  # credit of the target of each peak, by peak index


@dataclass(frozen=True)
class Truth:
    """What only the world knows: the true target cells."""

    targets: tuple[TargetSpec, ...]


@dataclass(frozen=True)
class GroundSpec:
    """The ground station (scenario ``ground:``): a radio node fixed at ``cell`` that repeats
    every UAV report it hears to the whole team (:mod:`uav_coop.sim.ground`). Its links to and
    from each UAV follow ``comms``, their own link class."""

    cell: Cell
    comms: CommsSpec = field(default_factory=CommsSpec)
    repeat: str = "freshest"  # freshest | once (uav_coop.sim.ground.GroundStation)

    def to_dict(self) -> dict[str, Any]:
        return {"cell": to_paper(self.cell), "comms": self.comms.to_dict(), "repeat": self.repeat}


@dataclass(frozen=True)
class PopupEvent:
    """The pop-up threat that appears in flight (scenario ``transit.popup``): from step
    ``step`` on, hazard ``intensity`` at ``centre`` (cells, 0-based) falling with ``radius``;
    a UAV within ``detect_range`` cells of the centre detects it."""

    centre: tuple[float, float]
    intensity: float
    radius: float
    step: int
    detect_range: float


@dataclass(frozen=True)
class TransitSpec:
    """The transit phase (scenario ``transit:``, seed 000 §4): each vehicle flies from its
    start to its goal across known hostile areas and possible pop-up areas; one pop-up
    threat appears in flight. Cells 0-based; lengths in cells; speed in cells per step."""

    goals: tuple[Cell, ...]
    hostile: tuple[tuple[tuple[float, float], float, float], ...]  # (centre, intensity, radius)
    popup_areas: tuple[tuple[tuple[float, float], float, float, float], ...]  # (centre, p, intensity, radius)
    popup: PopupEvent | None
    speed: float
    min_turn_radius: float
    lambdas: tuple[float, ...]
    max_steps: int
    #: Gains of the foraging model (eq. 3) that the scenario sets, as (name, value) pairs
    #: (see ``FORAGING_GAINS``); the others keep their defaults.
    foraging: tuple[tuple[str, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        def point(c: tuple[float, float]) -> list[float]:
            return [c[0] + 1, c[1] + 1]

        doc: dict[str, Any] = {
            "goals": [to_paper(g) for g in self.goals],
            "hostile": [{"centre": point(c), "intensity": i, "radius": r} for c, i, r in self.hostile],
            "popup_areas": [
                {"centre": point(c), "probability": p, "intensity": i, "radius": r} for c, p, i, r in self.popup_areas
            ],
            "dubins": {"speed": self.speed, "min_turn_radius": self.min_turn_radius},
            "lambdas": list(self.lambdas),
            "max_steps": self.max_steps,
        }
        if self.foraging:
            doc["foraging"] = dict(self.foraging)
        if self.popup is not None:
            e = self.popup
            doc["popup"] = {
                "centre": point(e.centre),
                "intensity": e.intensity,
                "radius": e.radius,
                "step": e.step,
                "detect_range": e.detect_range,
            }
        return doc


@dataclass(frozen=True)
class Scenario:
    public: PublicInfo
    truth: Truth
    planner: str = "mppp"
    planner_options: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    source: str = "<memory>"
    comms: CommsSpec = field(default_factory=CommsSpec)  # the world's channel model
    teammates: TeammateModel = field(default_factory=TeammateModel)  # the UAVs' policy between updates
    resend_window: int = 0  # radio.resend_window: steps of readings each report repeats
    ground: GroundSpec | None = None  # the ground station, if the scenario has one
    transit: TransitSpec | None = None  # the transit phase, if the scenario has one

    @property
    def name(self) -> str:
        return self.public.name

    def with_targets(self, cells: list[Cell]) -> Scenario:
        """The same scenario with the true targets moved (0-based cells, by peak order)."""
        targets = tuple(replace(t, cell=c) for t, c in zip(self.truth.targets, cells, strict=True))
        return replace(self, truth=Truth(targets))


def to_paper(cell: Cell) -> list[int]:
    """0-based library cell → the paper's 1-based ``[x, y]``."""
    return [cell[0] + 1, cell[1] + 1]
