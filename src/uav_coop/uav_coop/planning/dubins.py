"""Dubins paths: shortest forward-only curves with a minimum turn radius (seed 000 §4, its
reference [5]: Dubins 1957), written by hand (the ``dubins`` package does not build here).

A shortest path between two poses is one of six words of three segments, each a left turn
(L), a right turn (R) or a straight line (S): LSL, RSR, LSR, RSL, RLR, LRL. The segment
lengths come in closed form (Shkel and Lumelsky, 2001) in a frame where the start is at the
origin and the goal lies on the +x axis, scaled by the turn radius.

Units: metres and radians; headings counter-clockwise from +x. A :class:`DubinsPath`
samples itself, and :func:`max_turn_rate` checks a sampled trajectory against the limit.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

TWO_PI = 2.0 * math.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
#: Rounding slack on the existence tests: a word whose middle segment is 0 (a goal on one
#: circle from the start) sits exactly on the boundary, and rounding must not lose it.
EPS = 1e-9


def mod2pi(angle: float) -> float:
    """``angle`` in [0, 2π); within rounding (:data:`EPS`) of 2π it is 0, so that a turn of
    "minus nothing" is no turn rather than a full circle."""
    out = math.fmod(angle, TWO_PI)
    if out < 0:
        out += TWO_PI
    return 0.0 if out >= TWO_PI - EPS else out


@dataclass(frozen=True)
class Pose:
    """Position (m) and heading (rad, counter-clockwise from +x)."""

    x: float
    y: float
    theta: float


# Each word's normalised segment lengths (t, p, q) from the normalised distance d and the
# start/goal headings α, β relative to the start→goal line; None where the word does not exist.
_Solver = Callable[[float, float, float], tuple[float, float, float] | None]


def _lsl(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    p2 = 2 + d * d - 2 * math.cos(a - b) + 2 * d * (math.sin(a) - math.sin(b))
    if p2 < -EPS:
        return None
    p2 = max(p2, 0.0)
    tmp = math.atan2(math.cos(b) - math.cos(a), d + math.sin(a) - math.sin(b))
    return mod2pi(tmp - a), math.sqrt(p2), mod2pi(b - tmp)


def _rsr(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    p2 = 2 + d * d - 2 * math.cos(a - b) + 2 * d * (math.sin(b) - math.sin(a))
    if p2 < -EPS:
        return None
    p2 = max(p2, 0.0)
    tmp = math.atan2(math.cos(a) - math.cos(b), d - math.sin(a) + math.sin(b))
    return mod2pi(a - tmp), math.sqrt(p2), mod2pi(tmp - b)


def _lsr(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    p2 = -2 + d * d + 2 * math.cos(a - b) + 2 * d * (math.sin(a) + math.sin(b))
    if p2 < -EPS:
        return None
    p2 = max(p2, 0.0)
    p = math.sqrt(p2)
    tmp = math.atan2(-math.cos(a) - math.cos(b), d + math.sin(a) + math.sin(b)) - math.atan2(-2.0, p)
    return mod2pi(tmp - a), p, mod2pi(tmp - b)


def _rsl(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    p2 = d * d - 2 + 2 * math.cos(a - b) - 2 * d * (math.sin(a) + math.sin(b))
    if p2 < -EPS:
        return None
    p2 = max(p2, 0.0)
    p = math.sqrt(p2)
    tmp = math.atan2(math.cos(a) + math.cos(b), d - math.sin(a) - math.sin(b)) - math.atan2(2.0, p)
    return mod2pi(a - tmp), p, mod2pi(b - tmp)


def _rlr(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    c = (6 - d * d + 2 * math.cos(a - b) + 2 * d * (math.sin(a) - math.sin(b))) / 8
    if abs(c) > 1 + EPS:
        return None
    c = min(max(c, -1.0), 1.0)
    p = mod2pi(TWO_PI - math.acos(c))
    t = mod2pi(a - math.atan2(math.cos(a) - math.cos(b), d - math.sin(a) + math.sin(b)) + p / 2)
    return t, p, mod2pi(a - b - t + p)


def _lrl(d: float, a: float, b: float) -> tuple[float, float, float] | None:
    c = (6 - d * d + 2 * math.cos(a - b) + 2 * d * (math.sin(b) - math.sin(a))) / 8
    if abs(c) > 1 + EPS:
        return None
    c = min(max(c, -1.0), 1.0)
    p = mod2pi(TWO_PI - math.acos(c))
    t = mod2pi(-a - math.atan2(math.cos(a) - math.cos(b), d + math.sin(a) - math.sin(b)) + p / 2)
    return t, p, mod2pi(b - a - t + p)


_SOLVERS: dict[str, _Solver] = {"LSL": _lsl, "RSR": _rsr, "LSR": _lsr, "RSL": _rsl, "RLR": _rlr, "LRL": _lrl}


@dataclass(frozen=True)
class DubinsPath:
    """One Dubins word from ``start``: ``segments`` are the three segments' lengths (m) on
    circles of ``radius`` (m) for L and R, straight for S."""

    start: Pose
    radius: float
    word: str
    segments: tuple[float, float, float]

    @property
    def length(self) -> float:
        return sum(self.segments)

    def at(self, s: float) -> Pose:
        """The pose after arc length ``s`` (clamped to [0, length])."""
        s = min(max(s, 0.0), self.length)
        pose = self.start
        for kind, seg in zip(self.word, self.segments, strict=True):
            run = min(s, seg)
            pose = _advance(pose, kind, run, self.radius)
            s -= run
            if s <= 0:
                break
        return pose

    def sample(self, step: float) -> list[Pose]:
        """Poses every ``step`` metres of arc length from the start, and the end pose."""
        if step <= 0:
            raise ValueError(f"step must be positive, got {step}")
        n = math.floor(self.length / step)
        poses = [self.at(k * step) for k in range(n + 1)]
        if self.length - n * step > 1e-12:
            poses.append(self.at(self.length))
        return poses


def _advance(pose: Pose, kind: str, s: float, radius: float) -> Pose:
    """Move ``s`` metres along a segment of ``kind`` (L, S, R)."""
    if kind == "S":
        return Pose(pose.x + s * math.cos(pose.theta), pose.y + s * math.sin(pose.theta), pose.theta)
    turn = 1.0 if kind == "L" else -1.0
    theta = pose.theta + turn * s / radius
    # along a circle of the given radius centred left (L) or right (R) of the heading
    x = pose.x + turn * radius * (math.sin(theta) - math.sin(pose.theta))
    y = pose.y - turn * radius * (math.cos(theta) - math.cos(pose.theta))
    return Pose(x, y, mod2pi(theta))


def all_paths(start: Pose, goal: Pose, radius: float) -> list[DubinsPath]:
    """Every Dubins word that joins ``start`` to ``goal`` with turn radius ``radius`` (m),
    shortest first."""
    if not radius > 0 or not math.isfinite(radius):
        raise ValueError(f"radius must be a positive finite number, got {radius}")
    dx, dy = goal.x - start.x, goal.y - start.y
    d = math.hypot(dx, dy) / radius
    phi = math.atan2(dy, dx) if d > 0 else 0.0
    a, b = mod2pi(start.theta - phi), mod2pi(goal.theta - phi)
    out = []
    for word in WORDS:
        tpq = _SOLVERS[word](d, a, b)
        if tpq is not None:
            out.append(DubinsPath(start, radius, word, (tpq[0] * radius, tpq[1] * radius, tpq[2] * radius)))
    return sorted(out, key=lambda path: path.length)


def shortest_path(start: Pose, goal: Pose, radius: float) -> DubinsPath:
    """The shortest forward path from ``start`` to ``goal`` whose curvature never exceeds
    ``1 / radius`` (Dubins 1957)."""
    return all_paths(start, goal, radius)[0]


def max_turn_rate(poses: Sequence[Pose]) -> float:
    """The largest heading change per metre between consecutive poses (rad/m): at most
    ``1 / radius`` (plus rounding) on a Dubins-feasible trajectory."""
    worst = 0.0
    for p, q in itertools.pairwise(poses):
        ds = math.hypot(q.x - p.x, q.y - p.y)
        if ds <= 1e-12:
            continue
        dtheta = abs(math.remainder(q.theta - p.theta, TWO_PI))
        half = dtheta / 2
        # the arc of constant curvature from p to q is longer than the chord ds
        arc = ds * (half / math.sin(half)) if half > 1e-9 else ds
        worst = max(worst, dtheta / arc)
    return worst
