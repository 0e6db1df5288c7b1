"""The ground station's side of the transit phase: the replan after a pop-up threat."""

from __future__ import annotations

import time

from uav_coop.model import Scenario
from uav_coop.planning.pareto import (
    ParetoConfig,
)
from uav_coop.planning.risk import FloatGrid
from uav_coop.sim.radio import PlanUpdate, TransitReport
from uav_coop.sim.transit.planning import (
    known_hazard,
    plan_from,
    start_pose,
)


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
        solution = plan_from(poses, self.known + report.threat.grid(width, height), self.scenario, self.pareto)
        self.replan_ms = 1e3 * (time.perf_counter() - t0)
        paths = dict(zip(sorted(poses), solution.paths, strict=True))
        self.plan = PlanUpdate(1, paths, (report.threat,), solution, step)
        return self.plan
