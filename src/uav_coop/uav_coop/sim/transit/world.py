"""The truth of the transit phase (the mission engine holds it)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping

from uav_coop.model import Scenario
from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import (
    ForagingConfig,
    dubins_move,
)
from uav_coop.planning.risk import hazard_grid
from uav_coop.search.kinematics import Cell
from uav_coop.sim.radio import Threat
from uav_coop.sim.transit.planning import (
    known_areas,
    popup_threat,
    sample,
    start_pose,
)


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
            self.exposure[k] += ds * 0.5 * (sample(truth, previous.x, previous.y) + sample(truth, pose.x, pose.y))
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
