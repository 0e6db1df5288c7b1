"""Teammate estimation for OLFO (seed 000 §2): what a UAV believes a teammate is doing while
no news arrives.

Per teammate, a Kalman filter (filterpy) on a constant-velocity model in grid cells:
state ``[x, vx, y, vy]`` (cells, cells/step), one predict per simulated step with white
acceleration noise, measurements = the positions the teammate radioed (exact cells, small
noise for the grid's quantisation). The announced plan is the better predictor while it
lasts: a UAV flies its plan's cells one per step, so ``k`` steps after a report it is
expected at the plan's ``k``-th cell; beyond the plan the filter extrapolates. Predicted
cells are clamped to the grid.

Only received reports feed the estimator: it never sees the truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_coop.search.kinematics import Cell, quantize_heading


@dataclass(frozen=True)
class EstimatorConfig:
    """Noise of the teammate model. ``acceleration_var``: white-acceleration variance
    (cells²/step⁴), how much a UAV changes speed or turns between steps;
    ``measurement_var``: variance of a reported position (cells²; a cell is exact up to
    its width, uniform: 1/12)."""

    acceleration_var: float = 0.05
    measurement_var: float = 1.0 / 12.0
    initial_velocity_var: float = 1.0
    max_extrapolation: int = 5  # steps past the announced plan that the velocity is trusted
    max_ahead: int = 10_000  # steps after a report beyond which the prediction is held (default: never)


class TeammateEstimator:
    """One teammate, as one UAV sees it."""

    def __init__(self, start: Cell, heading: int, width: int, height: int, config: EstimatorConfig) -> None:
        self.width, self.height = width, height
        self.max_extrapolation = config.max_extrapolation
        self.max_ahead = config.max_ahead
        # filterpy imports scipy.stats (0.6 s): only a mission that estimates teammates pays it
        from filterpy.common import Q_discrete_white_noise
        from filterpy.kalman import KalmanFilter

        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.F = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 0.0, 1.0]])
        kf.H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
        kf.R = np.eye(2) * config.measurement_var
        kf.Q = Q_discrete_white_noise(dim=2, dt=1.0, var=config.acceleration_var, block_size=2)
        vx, vy = _unit(heading)
        kf.x = np.array([start[0], vx, start[1], vy], dtype=np.float64)
        kf.P = np.diag([config.measurement_var, config.initial_velocity_var, config.measurement_var, 1.0])
        self.kf = kf
        self.filter_step = 0  # the step the filter state refers to
        self.report_step = 0
        self.report_cell = start
        self.report_heading = heading
        self.plan: tuple[Cell, ...] = ()

    def update(self, step: int, cell: Cell, heading: int, plan: tuple[Cell, ...]) -> None:
        """A report sent at ``step``. An older report than the newest one seen is ignored
        (delayed messages can arrive out of order)."""
        if step < self.report_step:
            return
        while self.filter_step < step:
            self.kf.predict()
            self.filter_step += 1
        self.kf.update(np.array([cell[0], cell[1]], dtype=np.float64))
        self.report_step, self.report_cell, self.report_heading, self.plan = step, cell, heading, plan

    def predict(self, step: int) -> tuple[Cell, int]:
        """The teammate's expected cell and heading (45° units) at ``step``; beyond
        ``max_ahead`` steps after its last report, the prediction at ``max_ahead`` (it
        re-planned since, so further out the plan says less than where it was heading)."""
        ahead = min(step - self.report_step, self.max_ahead)
        if ahead <= 0:
            return self.report_cell, self.report_heading
        if ahead <= len(self.plan):
            cell = self.plan[ahead - 1]
            before = self.plan[ahead - 2] if ahead >= 2 else self.report_cell
            heading = (
                self.report_heading if cell == before else quantize_heading(cell[0] - before[0], cell[1] - before[1])
            )
            return cell, heading
        # Beyond the plan: the filter's velocity from the plan's end (or from the filter's
        # estimate without a plan), for at most ``max_extrapolation`` steps. A searching UAV
        # re-plans every step, so a straight line further out is a guess, not a prediction.
        past = min(ahead - len(self.plan), self.max_extrapolation)
        vx, vy = float(self.kf.x[1]), float(self.kf.x[3])
        if self.plan:
            px, py = self.plan[-1][0] + vx * past, self.plan[-1][1] + vy * past
        else:
            px, py = self.report_cell[0] + vx * past, self.report_cell[1] + vy * past
        cell = (int(np.clip(round(px), 0, self.width - 1)), int(np.clip(round(py), 0, self.height - 1)))
        moving = abs(vx) + abs(vy) > 1e-9
        heading = quantize_heading(vx, vy) if moving else self.report_heading
        return cell, heading

    def path(self, start_step: int, end_step: int) -> list[Cell]:
        """Expected cells at steps ``start_step..end_step`` (inclusive)."""
        return [self.predict(k)[0] for k in range(start_step, end_step + 1)]


def _unit(heading: int) -> tuple[float, float]:
    angle = heading * np.pi / 4
    return float(round(np.cos(angle))), float(round(np.sin(angle)))


#: The policies a UAV can use for a teammate it has no fresh news from.
POLICIES = ("naive", "olfo")


@dataclass(frozen=True)
class TeammateModel:
    """How a UAV treats teammates between their updates.

    ``naive``: use the last received state as is. ``olfo``: open-loop feedback (seed 000
    §2): a stale teammate is planned at its predicted state now (:class:`TeammateEstimator`),
    so the local PPP/MPPP negotiation re-plans it from there and its predicted trajectory
    enters the expanded merit functions ``D^i``. With ``predicted_sites``, the cells it is
    predicted to cover from its last report until the next update the Markov predictor
    expects (eq. 16's worst case ``l_j*``) also count as visited sites of ``D`` (not as
    sensed: their readings are unknown); off by default, it did worse in our comparison
    (docs/comms.md). The UAV re-plans every step with whatever arrived: a moving horizon."""

    policy: str = "naive"
    thresholds: tuple[float, ...] = (1.0, 3.0, 6.0, 12.0)  # eq. 5's l_1..l_max, steps
    max_order: int = 2
    order: int | None = None  # None: chosen from data (BIC)
    estimator: EstimatorConfig = EstimatorConfig()
    predicted_sites: bool = False  # OLFO: the predicted coverage also lowers D (an ablation; see docs/comms.md)

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"teammate policy must be one of {', '.join(POLICIES)}, got {self.policy!r}")
