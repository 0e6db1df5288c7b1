"""Online refinement of the reference paths: the foraging model (seed 000 eq. 2–3) flown by
Dubins cars.

Each UAV i (eq. 2: ẋ_i = v_i) asks for the acceleration of eq. 3,

    u_i = −k_p ê_p^i − k_v ê_v^i
          + k_r Σ_{j≠i} exp(−‖ê_p^i − ê_p^j‖² / r_s²) (ê_p^i − ê_p^j)
          − k_f (∇J_i(x_i) + d_f^i),

with e_p^i = x_i − x̄ and e_v^i = v_i − v̄ its offsets from the swarm's mean position and
velocity (hats: with the sensing errors d_p, d_v), and J_i = ½‖x − r_i‖² + w_risk h(x):
attraction to the reference point r_i, which runs ``lookahead`` cells ahead of the UAV's
progress along its reference path, plus the hazard it knows of. A Dubins car cannot
follow u_i exactly: it keeps its speed and turns toward the direction of v_i + u_i dt, at
most ``speed dt / min_turn_radius`` per step. So the turn limit holds by construction;
:func:`uav_coop.planning.dubins.max_turn_rate` checks it on flown trajectories.

A UAV that reaches its goal (within ``arrival_radius``) stops and leaves the swarm sums.
Teammates out of contact enter the sums at the state the caller gives (their OLFO
estimates). Units: cells and steps; headings in radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop.planning.dubins import Pose, mod2pi
from uav_coop.planning.risk import FloatGrid

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class ForagingConfig:
    """Gains of eq. 3 and the Dubins limits (cells, steps)."""

    k_p: float = 0.02  # cohesion with the swarm's centre
    k_v: float = 0.2  # alignment with the swarm's velocity
    k_r: float = 3.0  # repulsion gain
    r_s: float = 2.5  # repulsion range, cells
    k_f: float = 0.6  # desire to follow the profile (the reference path and J_i)
    risk_weight: float = 20.0  # w_risk in J_i: strong enough to bend a flight round a threat
    speed: float = 0.5  # cells per step
    min_turn_radius: float = 1.5  # cells
    lookahead: float = 3.0  # cells ahead of the UAV's progress along its reference
    arrival_radius: float = 1.0  # cells
    sensing_sigma: float = 0.0  # standard deviation of d_p, d_v, d_f (cells, cells/step)

    def __post_init__(self) -> None:
        for name in ("k_p", "k_v", "k_r", "k_f", "risk_weight", "sensing_sigma"):
            if not (getattr(self, name) >= 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be a finite number >= 0, got {getattr(self, name)}")
        for name in ("r_s", "speed", "min_turn_radius", "lookahead", "arrival_radius"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be a positive finite number, got {getattr(self, name)}")

    @property
    def max_turn(self) -> float:
        """Largest heading change per step (rad): arc ``speed`` on the tightest circle."""
        return self.speed / self.min_turn_radius


class Reference:
    """A reference path as a polyline through cell centres, walked by arc length. One point
    is a path of length 0 (a UAV that starts at its goal)."""

    def __init__(self, points: Sequence[tuple[float, float]]) -> None:
        if len(points) < 1:
            raise ValueError("a reference path needs at least 1 point, got none")
        if len(points) == 1:
            points = [points[0], points[0]]
        self.points = np.asarray(points, dtype=float)
        seg = np.diff(self.points, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.cum[-1])

    def at(self, s: float) -> Vec:
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.cum, s, side="right") - 1)
        k = min(k, len(self.seg_len) - 1)
        if self.seg_len[k] == 0:
            return np.asarray(self.points[k], dtype=float)
        f = (s - self.cum[k]) / self.seg_len[k]
        return np.asarray(self.points[k] + f * (self.points[k + 1] - self.points[k]), dtype=float)

    def progress(self, x: Vec, near: float, window: float) -> float:
        """Arc length of the point of the path closest to ``x`` within ``near ± window``
        (a window keeps a path that doubles back from snapping ahead); the first such
        segment on a tie."""
        idx = np.nonzero((self.cum[1:] >= near - window) & (self.cum[:-1] <= near + window) & (self.seg_len > 0))[0]
        if idx.size == 0:
            return near
        a, ab = self.points[idx], self.points[idx + 1] - self.points[idx]
        f = np.clip(((x - a) * ab).sum(axis=1) / self.seg_len[idx] ** 2, 0.0, 1.0)
        gap = a + f[:, None] * ab - x
        j = int(np.argmin(np.hypot(gap[:, 0], gap[:, 1])))
        return float(self.cum[idx[j]] + f[j] * self.seg_len[idx[j]])


Gradient = tuple[FloatGrid, FloatGrid]


def gradient_grids(hazard: FloatGrid) -> Gradient:
    """The grid's central differences (∂h/∂x, ∂h/∂y), each shaped like ``hazard``."""
    gx, gy = (np.asarray(g, dtype=float) for g in np.gradient(hazard))
    return gx, gy


def hazard_gradient(hazard: FloatGrid, x: Vec, gradient: Gradient | None = None) -> Vec:
    """∇h at a point (bilinear interpolation of the grid's central differences; pass
    ``gradient`` = :func:`gradient_grids` of ``hazard`` to reuse them)."""
    gx, gy = gradient_grids(hazard) if gradient is None else gradient
    width, height = hazard.shape
    px, py = float(np.clip(x[0], 0, width - 1)), float(np.clip(x[1], 0, height - 1))
    i, j = min(int(px), width - 2) if width > 1 else 0, min(int(py), height - 2) if height > 1 else 0
    fx, fy = px - i, py - j

    def interp(g: FloatGrid) -> float:
        if width == 1 or height == 1:
            return float(g[i, j])
        return float(
            (1 - fx) * (1 - fy) * g[i, j]
            + fx * (1 - fy) * g[i + 1, j]
            + (1 - fx) * fy * g[i, j + 1]
            + fx * fy * g[i + 1, j + 1]
        )

    return np.array([interp(gx), interp(gy)])


@dataclass
class Flyer:
    """One UAV in flight: its pose, progress along its reference, and whether it arrived."""

    pose: Pose
    reference: Reference
    goal: tuple[float, float]
    progress: float = 0.0
    arrived: bool = False

    @property
    def position(self) -> Vec:
        return np.array([self.pose.x, self.pose.y])

    def velocity(self, speed: float) -> Vec:
        return np.zeros(2) if self.arrived else speed * np.array([math.cos(self.pose.theta), math.sin(self.pose.theta)])


def foraging_controls(
    flyers: Sequence[Flyer],
    hazard: FloatGrid,
    config: ForagingConfig,
    rng: np.random.Generator | None = None,
    gradient: Gradient | None = None,
    only: int | None = None,
) -> list[Vec]:
    """Eq. 3's u_i for every UAV still flying (zero for those arrived). ``rng`` draws the
    sensing errors when ``config.sensing_sigma > 0`` (seeded: same seed, same flight).
    ``gradient``: :func:`gradient_grids` of ``hazard``, if the caller has it. ``only``: the
    one UAV whose u_i is wanted (a UAV deciding on its own view of the team); the others
    stay zero, and their sensing errors are still drawn, so the stream is the same."""
    flying = [k for k, f in enumerate(flyers) if not f.arrived]
    out = [np.zeros(2) for _ in flyers]
    if not flying:
        return out
    grads = gradient_grids(hazard) if gradient is None else gradient
    pos = np.array([flyers[k].position for k in flying])
    vel = np.array([flyers[k].velocity(config.speed) for k in flying])
    sigma = config.sensing_sigma

    def noise() -> Vec:
        if sigma > 0 and rng is not None:
            return np.asarray(rng.normal(0.0, sigma, 2), dtype=float)
        return np.zeros(2)

    centre, mean_v = pos.mean(axis=0), vel.mean(axis=0)
    e_p = np.array([pos[n] - centre - noise() for n in range(len(flying))])
    e_v = np.array([vel[n] - mean_v - noise() for n in range(len(flying))])
    for n, k in enumerate(flying):
        if only is not None and k != only:
            noise()  # its d_f: keeps the draws in step with a full evaluation
            continue
        f = flyers[k]
        diff = e_p[n] - e_p  # ê_p^i − ê_p^j for every j (0 for j = i)
        weight = np.exp(-np.sum(diff**2, axis=1) / config.r_s**2)
        weight[n] = 0.0
        repulsion = config.k_r * (weight[:, None] * diff).sum(axis=0)
        target = f.reference.at(f.progress + config.lookahead)
        grad_j = (f.position - target) + config.risk_weight * hazard_gradient(hazard, f.position, grads)
        out[k] = -config.k_p * e_p[n] - config.k_v * e_v[n] + repulsion - config.k_f * (grad_j + noise())
    return out


def foraging_step(
    flyers: Sequence[Flyer],
    hazard: FloatGrid,
    config: ForagingConfig,
    rng: np.random.Generator | None = None,
    views: Sequence[Sequence[Flyer]] | None = None,
    hazards: Sequence[FloatGrid] | None = None,
) -> None:
    """Advance every flying UAV one step (dt = 1) under eq. 3 and the Dubins limits, in
    place. ``views``, if given, holds each UAV's picture of the team (``views[i][j]``: what
    UAV i believes of UAV j, e.g. its last report or its OLFO estimate); the swarm sums of
    UAV i use it, with UAV i's own true state in place of ``views[i][i]``. Without views
    every UAV sees the truth (perfect communication). ``hazards``, if given, is what each
    UAV knows of the hazard (``hazard`` otherwise)."""
    if views is None and hazards is None:
        controls = foraging_controls(flyers, hazard, config, rng)
    else:
        # the gradient of each distinct hazard grid once, not once per UAV and view
        grids = [hazard if hazards is None else hazards[k] for k in range(len(flyers))]
        gradients = {id(g): gradient_grids(g) for g in grids}
        controls = [
            foraging_controls(
                [f if j == k or views is None else views[k][j] for j, f in enumerate(flyers)],
                grids[k],
                config,
                rng,
                gradients[id(grids[k])],
                only=k,
            )[k]
            for k in range(len(flyers))
        ]
    for k, f in enumerate(flyers):
        if f.arrived:
            continue
        f.pose = dubins_move(f.pose, turn_toward(f, controls[k], config), config.speed)
        advance_progress(f, config)
        if math.dist((f.pose.x, f.pose.y), f.goal) <= config.arrival_radius:
            f.arrived = True


def turn_toward(flyer: Flyer, control: Vec, config: ForagingConfig) -> float:
    """The heading change (rad) a Dubins car makes this step to steer toward the direction
    of v_i + u_i dt (eq. 2–3), saturated to ``config.max_turn``: the turn limit holds by
    construction."""
    want = flyer.velocity(config.speed) + control
    desired = math.atan2(want[1], want[0]) if np.hypot(*want) > 1e-12 else flyer.pose.theta
    return max(-config.max_turn, min(config.max_turn, math.remainder(desired - flyer.pose.theta, 2 * math.pi)))


def dubins_move(pose: Pose, turn: float, speed: float) -> Pose:
    """One step (dt = 1) of a Dubins car at ``speed`` (cells/step) that turns by ``turn``
    (rad) at a constant rate over the step: the arc, by its chord 2R sin(turn/2) along the
    mean heading (R = speed / |turn|), stable as the turn goes to 0."""
    half = 0.5 * turn
    chord = speed * (math.sin(half) / half if abs(half) > 1e-12 else 1.0)
    x = pose.x + chord * math.cos(pose.theta + half)
    y = pose.y + chord * math.sin(pose.theta + half)
    return Pose(x, y, mod2pi(pose.theta + turn))


def advance_progress(flyer: Flyer, config: ForagingConfig) -> None:
    """Move the UAV's progress along its reference to the closest point near the old one
    (after a move; never backwards)."""
    window = 2 * config.lookahead + config.speed
    flyer.progress = max(flyer.progress, flyer.reference.progress(flyer.position, flyer.progress, window))
