"""Risk over the ground (seed 000 §4): known hostile areas and possible pop-up areas as
hazard-rate fields on the grid, and survival along a path.

Units: lengths in cells (one cell is the unit of length, as in the search grid), a hazard
rate in 1/cell: flying a short distance ``ds`` through hazard ``h`` is survived with
probability ``exp(-h ds)``, so a path survives with ``exp(-∫ h ds)`` and its risk exposure
``∫ h ds = -log(survival)`` is what the planner adds up.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatGrid = NDArray[np.float64]
Point = tuple[float, float]


@dataclass(frozen=True)
class HostileArea:
    """A known threat: hazard rate ``intensity`` (1/cell) at ``centre`` (cells), falling as
    ``exp(-(d / radius)²)`` with the distance ``d``."""

    centre: Point
    intensity: float
    radius: float

    def __post_init__(self) -> None:
        if not (self.intensity >= 0 and math.isfinite(self.intensity)):
            raise ValueError(f"intensity must be a finite number >= 0, got {self.intensity}")
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise ValueError(f"radius must be a positive finite number, got {self.radius}")


@dataclass(frozen=True)
class PopupArea:
    """A possible pop-up threat: present with probability ``probability`` at ``centre``,
    falling as ``exp(-(d / radius)²)``; if present, its hazard rate is ``intensity``. The
    offline planner sees its expected hazard, ``probability × intensity`` at the centre."""

    centre: Point
    probability: float
    intensity: float
    radius: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"probability must be in [0, 1], got {self.probability}")
        HostileArea(self.centre, self.intensity, self.radius)  # the same checks

    def expected(self) -> HostileArea:
        return HostileArea(self.centre, self.probability * self.intensity, self.radius)


def hazard_grid(width: int, height: int, hostile: Sequence[HostileArea], popups: Sequence[PopupArea] = ()) -> FloatGrid:
    """The hazard rate (1/cell) at every cell centre, shape ``(width, height)`` indexed
    ``[x, y]`` (0-based cells): the known areas' sum plus the pop-up areas' expected hazard."""
    xs = np.arange(width, dtype=float)[:, None]
    ys = np.arange(height, dtype=float)[None, :]
    grid = np.zeros((width, height))
    for area in [*hostile, *(p.expected() for p in popups)]:
        cx, cy = area.centre
        grid += area.intensity * np.exp(-((xs - cx) ** 2 + (ys - cy) ** 2) / area.radius**2)
    return grid


def exposure(hazard: FloatGrid, cells: Sequence[tuple[int, int]]) -> float:
    """Risk exposure ``∫ h ds`` along a path through the given cells, each step a straight
    segment between cell centres with the trapezoid rule (the planner's edge cost)."""
    total = 0.0
    for (ax, ay), (bx, by) in itertools.pairwise(cells):
        total += math.hypot(bx - ax, by - ay) * 0.5 * (hazard[ax, ay] + hazard[bx, by])
    return total


def survival(hazard: FloatGrid, cells: Sequence[tuple[int, int]]) -> float:
    """Probability of surviving the path: ``exp(-exposure)``."""
    return math.exp(-exposure(hazard, cells))
