"""Reference paths smoothed into curves a Dubins car can fly (seed 000 §4: the offline
Pareto paths run from cell to cell; the UAVs fly them with a bounded turn rate).

A grid path is first thinned to its waypoints (Ramer–Douglas–Peucker: drop every cell
within ``tolerance`` of the line through its neighbours' waypoints). Each waypoint gets a
heading, and consecutive poses are joined by the shortest Dubins path between them
(:func:`uav_coop.planning.dubins.shortest_path`). Joined Dubins paths keep a continuous
heading and a curvature of at most ``1 / radius`` everywhere, so the curve is feasible by
construction. A waypoint's heading is the one of three candidates (the bisector of its two
segments, the incoming and the outgoing direction) that makes the way to it and on to the
next waypoint shortest; the goal's heading is free, chosen the same way. A waypoint closer
than ``2 radius`` to the previous one is dropped (a Dubins path between close poses with
different headings loops), unless it is the goal.

Units: cells and radians, as the transit phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_coop.planning.dubins import Pose, shortest_path

Point = tuple[float, float]


@dataclass(frozen=True)
class SmoothingConfig:
    """``radius``: the Dubins car's minimum turn radius (cells); ``tolerance``: how far (cells)
    the waypoint polyline may cut the grid path; ``spacing``: the curve's sample spacing."""

    radius: float
    tolerance: float = 0.75
    spacing: float = 0.25

    def __post_init__(self) -> None:
        for name in ("radius", "tolerance", "spacing"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a positive finite number, got {value}")


def simplify(points: Sequence[Point], tolerance: float) -> list[int]:
    """Ramer–Douglas–Peucker: the indices of the points kept (the first and last always)."""
    if len(points) <= 2:
        return list(range(len(points)))
    keep = {0, len(points) - 1}
    stack = [(0, len(points) - 1)]
    while stack:
        a, b = stack.pop()
        (ax, ay), (bx, by) = points[a], points[b]
        length = math.hypot(bx - ax, by - ay)
        worst, at = -1.0, -1
        for k in range(a + 1, b):
            px, py = points[k]
            if length == 0:
                d = math.hypot(px - ax, py - ay)
            else:
                d = abs((bx - ax) * (ay - py) - (ax - px) * (by - ay)) / length
            if d > worst:
                worst, at = d, k
        if worst > tolerance:
            keep.add(at)
            stack += [(a, at), (at, b)]
    return sorted(keep)


def _direction(a: Point, b: Point) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def smooth_path(path: Sequence[Point], start: Pose, config: SmoothingConfig) -> list[Pose]:
    """A Dubins-feasible curve from ``start`` along ``path`` (cells; its first point is where
    the UAV is, replaced by ``start``) to its last point, as poses every ``config.spacing``
    cells of arc. A path of one point gives ``[start]``."""
    points: list[Point] = [(start.x, start.y), *((float(x), float(y)) for x, y in path[1:])]
    if len(points) == 1 or (math.dist(points[0], points[-1]) == 0 and len(points) == 2):
        return [start]
    kept = [points[i] for i in simplify(points, config.tolerance)]
    waypoints = [kept[0]]
    for k, p in enumerate(kept[1:], start=1):
        if k == len(kept) - 1 or math.dist(waypoints[-1], p) >= 2 * config.radius:
            waypoints.append(p)
    if len(waypoints) >= 2 and math.dist(waypoints[-1], waypoints[-2]) < 1e-9:
        waypoints.pop()
    if len(waypoints) == 1:
        return [start]
    poses = [start]
    curve: list[Pose] = [start]
    for k in range(1, len(waypoints)):
        here, previous = waypoints[k], waypoints[k - 1]
        incoming = _direction(previous, here)
        candidates = [incoming]
        if k + 1 < len(waypoints):
            outgoing = _direction(here, waypoints[k + 1])
            bisector = math.atan2(math.sin(incoming) + math.sin(outgoing), math.cos(incoming) + math.cos(outgoing))
            candidates += [bisector, outgoing]
        else:
            candidates.append(_direction((poses[-1].x, poses[-1].y), here))

        def cost(theta: float, k: int = k, here: Point = here) -> float:
            leg = shortest_path(poses[-1], Pose(here[0], here[1], theta), config.radius).length
            if k + 1 < len(waypoints):
                nxt = waypoints[k + 1]
                leg += shortest_path(
                    Pose(here[0], here[1], theta), Pose(nxt[0], nxt[1], _direction(here, nxt)), config.radius
                ).length
            return leg

        theta = min(candidates, key=cost)
        target = Pose(here[0], here[1], theta)
        segment = shortest_path(poses[-1], target, config.radius).sample(config.spacing)
        curve += segment[1:]
        poses.append(target)
    return curve
