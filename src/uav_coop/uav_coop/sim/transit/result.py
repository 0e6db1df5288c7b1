"""The transit's record: :class:`TransitResult`, its part of ``results.json``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uav_coop.planning.pareto import (
    ParetoSolution,
)
from uav_coop.search.kinematics import Cell
from uav_coop.sim.transit.world import TransitWorld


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

    def summary(self) -> str:
        """One line for a log: steps, arrivals, survival, turn violations, the pop-up."""
        survival = ", ".join(f"{x:.3f}" for x in self.survival)
        popup = self.popup
        avoided = "avoided" if popup.get("avoided") else "not avoided" if popup.get("scheduled") else "none"
        return (
            f"transit over after {self.steps} steps: arrived {sum(self.arrived)}/{len(self.arrived)}, survival "
            f"{survival}, turn-limit violations {self.turn_violations}, pop-up {avoided}"
        )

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


def _paper(path: Sequence[Cell]) -> list[list[int]]:
    return [[x + 1, y + 1] for x, y in path]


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
