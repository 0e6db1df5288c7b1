"""The world: the only holder of the truth. Integrates kinematics, senses, detects targets.

Used by the in-process runner and (later) by the ROS world node, so that both advance the
mission by the same code.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from uav_coop.model import PublicInfo, Truth
from uav_coop.search.kinematics import Cell, step
from uav_coop.search.planners import VehicleState


@dataclass(frozen=True)
class Reading:
    """One vehicle's sensor reading at step ``k`` (seed 001 eq. 4): its cell and, when a
    target stands there, that target's peak index (reading 1), else ``None`` (reading 0)."""

    vehicle_id: int
    step: int
    cell: Cell
    found_peak: int | None


class World:
    """Truth, kinematics and sensing for one mission. Target ids are their peak indices."""

    def __init__(self, public: PublicInfo, truth: Truth) -> None:
        self.public = public
        self.step = 0
        self.states: dict[int, VehicleState] = {
            i: VehicleState(i, v.start, v.heading) for i, v in enumerate(public.vehicles)
        }
        self._target_at: dict[Cell, int] = {t.cell: t.peak for t in truth.targets}
        self.priorities = {t.peak: t.priority for t in truth.targets}
        self.found_step: dict[int, int] = {}
        self.found_by: dict[int, int] = {}
        self.lost: set[int] = set()

    def mark_lost(self, vehicle_id: int) -> None:
        """Take a vehicle out of the mission (its process stopped answering): it neither
        moves nor senses from now on."""
        self.lost.add(vehicle_id)

    @property
    def all_found(self) -> bool:
        return len(self.found_step) == len(self._target_at)

    @property
    def credits(self) -> int:
        return sum(self.priorities[t] for t in self.found_step)

    def sense(self) -> list[Reading]:
        """Every vehicle samples its own cell (seed 001 eq. 4); a target on it is found.
        Two vehicles on one target at once: the lower id is credited."""
        readings = []
        for vid in sorted(self.states):
            if vid in self.lost:
                continue
            cell = self.states[vid].cell
            target = self._target_at.get(cell)
            if target is not None and target not in self.found_step:
                self.found_step[target] = self.step
                self.found_by[target] = vid
            readings.append(Reading(vid, self.step, cell, target))
        return readings

    def advance(self, wanted_headings: Mapping[int, int]) -> None:
        """Apply each vehicle's control (seed 001 eq. 1 with saturation and the boundary
        rule) and advance time by one step. A vehicle without a command holds its heading."""
        w, h = self.public.width, self.public.height
        for vid, state in self.states.items():
            if vid in self.lost:
                continue
            wanted = wanted_headings.get(vid, state.heading)
            cell, heading = step(state.cell, state.heading, wanted, w, h)
            self.states[vid] = VehicleState(vid, cell, heading)
        self.step += 1
