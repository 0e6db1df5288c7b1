"""One UAV's side of the transit phase (the UAV node and the in-process team)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uav_coop.model import Scenario
from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import (
    Flyer,
    ForagingConfig,
    Gradient,
    Reference,
    advance_progress,
    foraging_controls,
    gradient_grids,
    turn_toward,
)
from uav_coop.planning.risk import FloatGrid
from uav_coop.planning.smoothing import SmoothingConfig, smooth_path
from uav_coop.search.kinematics import Cell
from uav_coop.sim.radio import PlanUpdate, Threat, TransitReport
from uav_coop.sim.transit.planning import (
    known_hazard,
    start_pose,
)

#: OLFO's constant-velocity prediction runs at most this many steps past the last report.
OLFO_MAX_STEPS = 20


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
