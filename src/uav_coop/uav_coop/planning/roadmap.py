"""Waypoints sampled by importance on a Voronoi partition (seed 000 §4: "the whole x-y space
is sampled according to the importance of each spot: where the change of the objective
function is larger, the spot is more important"), and the cheapest path through them.

Importance of a cell: the magnitude of the hazard's gradient, plus a floor (``uniform`` of
its mean) so that flat ground still gets waypoints. ``samples`` waypoints are drawn with
probability proportional to it (jittered inside their cell), plus every start and goal
and the grid's corners. Two waypoints are neighbours when their Voronoi cells share an
edge: the Delaunay triangulation (``scipy.spatial.Delaunay``, the Voronoi diagram's
dual). Each edge costs what the grid planner charges, ``∫ h ds + w_len · length``, the
integral by the trapezoid rule on samples at most ``resolution`` cells apart (the hazard
read bilinearly). Dijkstra (``scipy.sparse.csgraph``) then finds the cheapest waypoint
path. Unlike the grid planner, a path may head in any direction; it is exact on its graph,
not on the plane.

Units: cells; hazard in 1/cell; the grid is (width, height), cell (x, y) centred at (x, y).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import Delaunay

from uav_coop.planning.risk import FloatGrid

Points = NDArray[np.float64]


@dataclass(frozen=True)
class RoadmapConfig:
    """``samples``: waypoints drawn by importance; ``uniform``: the importance floor as a
    share of the mean importance; ``length_weight``: w_len (as ParetoConfig's);
    ``resolution``: the longest step (cells) of an edge's risk integral."""

    samples: int = 400
    uniform: float = 0.25
    length_weight: float = 0.05
    resolution: float = 0.5

    def __post_init__(self) -> None:
        if self.samples < 0:
            raise ValueError(f"samples must be >= 0, got {self.samples}")
        for name in ("uniform", "length_weight"):
            if not (getattr(self, name) >= 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be a finite number >= 0, got {getattr(self, name)}")
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(f"resolution must be a positive finite number, got {self.resolution}")


def importance(hazard: FloatGrid, uniform: float) -> FloatGrid:
    """|∇h| per cell plus ``uniform`` times its mean (all equal on a flat map), shape of
    ``hazard``."""
    gx, gy = np.gradient(hazard) if min(hazard.shape) > 1 else (np.zeros_like(hazard), np.zeros_like(hazard))
    magnitude = np.hypot(gx, gy)
    mean = float(magnitude.mean())
    return np.asarray(magnitude + (uniform * mean if mean > 0 else 1.0), dtype=float)


def sample_waypoints(hazard: FloatGrid, anchors: Points, config: RoadmapConfig, rng: np.random.Generator) -> Points:
    """The anchors (starts and goals, shape (k, 2)), the grid's corners and ``samples``
    cells drawn by :func:`importance`, jittered within ±0.5 cell; shape (n, 2)."""
    width, height = hazard.shape
    weight = importance(hazard, config.uniform).ravel()
    cells = rng.choice(weight.size, size=config.samples, p=weight / weight.sum())
    xs, ys = np.divmod(cells, height)
    jitter = rng.uniform(-0.5, 0.5, (config.samples, 2))
    drawn = np.clip(np.column_stack([xs, ys]) + jitter, 0.0, [width - 1, height - 1])
    corners = np.array([[0, 0], [width - 1, 0], [0, height - 1], [width - 1, height - 1]], dtype=float)
    return np.unique(np.vstack([anchors, corners, drawn]), axis=0)


def bilinear(hazard: FloatGrid, points: Points) -> NDArray[np.float64]:
    """The hazard at continuous points (shape (m, 2)), read bilinearly between cell centres."""
    width, height = hazard.shape
    x = np.clip(points[:, 0], 0, width - 1)
    y = np.clip(points[:, 1], 0, height - 1)
    i = np.minimum(x.astype(int), max(width - 2, 0))
    j = np.minimum(y.astype(int), max(height - 2, 0))
    fx, fy = x - i, y - j
    i1, j1 = np.minimum(i + 1, width - 1), np.minimum(j + 1, height - 1)
    return np.asarray(
        (1 - fx) * (1 - fy) * hazard[i, j]
        + fx * (1 - fy) * hazard[i1, j]
        + (1 - fx) * fy * hazard[i, j1]
        + fx * fy * hazard[i1, j1],
        dtype=float,
    )


def segment_costs(hazard: FloatGrid, a: Points, b: Points, config: RoadmapConfig) -> tuple[Points, Points]:
    """``(risk, length)`` of the segments a[k] → b[k] (shapes (m, 2)): ∫ h ds by the
    trapezoid rule on at most ``resolution``-cell steps, and the Euclidean length."""
    length = np.hypot(*(b - a).T)
    steps = np.maximum(1, np.ceil(length / config.resolution)).astype(int)
    risk = np.zeros(len(a))
    for n in np.unique(steps):  # one vectorised pass per step count
        rows = np.nonzero(steps == n)[0]
        t = np.linspace(0.0, 1.0, n + 1)
        pts = a[rows, None, :] + t[None, :, None] * (b[rows] - a[rows])[:, None, :]
        h = bilinear(hazard, pts.reshape(-1, 2)).reshape(len(rows), n + 1)
        risk[rows] = length[rows] / n * (h.sum(axis=1) - 0.5 * (h[:, 0] + h[:, -1]))
    return risk, length


@dataclass(frozen=True)
class Roadmap:
    """Waypoints (shape (n, 2)) and their Voronoi-neighbour edges with costs."""

    points: Points
    edges: NDArray[np.int64]  # shape (m, 2), i < j
    risk: Points
    length: Points
    length_weight: float

    def index(self, point: tuple[float, float]) -> int:
        d = np.hypot(*(self.points - np.asarray(point, dtype=float)).T)
        k = int(np.argmin(d))
        if d[k] > 1e-9:
            raise ValueError(f"{point} is not a waypoint of this roadmap")
        return k

    @cached_property
    def graph(self) -> csr_matrix:
        """The edges as a symmetric sparse matrix of costs, built on the first query."""
        n = len(self.points)
        cost = self.risk + self.length_weight * self.length
        return coo_matrix(
            (np.concatenate([cost, cost]), (np.concatenate(self.edges.T[::-1]), np.concatenate(self.edges.T))),
            shape=(n, n),
        ).tocsr()

    def path(self, start: tuple[float, float], goal: tuple[float, float]) -> RoadmapPath:
        """The cheapest waypoint path from ``start`` to ``goal`` (both waypoints)."""
        s, g = self.index(start), self.index(goal)
        dist, pred = dijkstra(self.graph, indices=s, return_predecessors=True)
        if not np.isfinite(dist[g]):
            raise ValueError(f"no roadmap path from {start} to {goal}")
        order = [g]
        while order[-1] != s:
            order.append(int(pred[order[-1]]))
        order.reverse()
        pts = self.points[order]
        risk, length = segment_costs_on(self, order)
        return RoadmapPath(pts, float(risk), float(length), float(dist[g]))


def segment_costs_on(roadmap: Roadmap, order: list[int]) -> tuple[float, float]:
    """``(risk, length)`` of a waypoint path given as roadmap indices, edge by edge."""
    lookup = {(int(i), int(j)): k for k, (i, j) in enumerate(roadmap.edges)}
    risk = length = 0.0
    for a, b in itertools.pairwise(order):
        k = lookup[(min(a, b), max(a, b))]
        risk += float(roadmap.risk[k])
        length += float(roadmap.length[k])
    return risk, length


@dataclass(frozen=True)
class RoadmapPath:
    """Waypoints (shape (p, 2)) from start to goal, and their risk exposure, length and
    cost (risk + w_len · length)."""

    points: Points
    risk: float
    length: float
    cost: float


def build_roadmap(
    hazard: FloatGrid,
    anchors: list[tuple[float, float]],
    config: RoadmapConfig | None = None,
    rng: np.random.Generator | None = None,
) -> Roadmap:
    """Waypoints by importance plus ``anchors``, joined where their Voronoi cells touch."""
    config = config or RoadmapConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    points = sample_waypoints(hazard, np.asarray(anchors, dtype=float).reshape(-1, 2), config, rng)
    triangles = Delaunay(points).simplices
    pairs = np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [0, 2]]])
    edges = np.unique(np.sort(pairs, axis=1), axis=0)
    risk, length = segment_costs(hazard, points[edges[:, 0]], points[edges[:, 1]], config)
    return Roadmap(points, edges, risk, length, config.length_weight)


def polyline_cost(hazard: FloatGrid, points: Points, config: RoadmapConfig) -> tuple[float, float]:
    """``(risk, length)`` of any polyline (shape (p, 2)) by the roadmap's edge rule: how a
    grid path and a roadmap path are compared on one measure."""
    if len(points) < 2:
        return 0.0, 0.0
    risk, length = segment_costs(hazard, points[:-1], points[1:], config)
    return float(risk.sum()), float(length.sum())
