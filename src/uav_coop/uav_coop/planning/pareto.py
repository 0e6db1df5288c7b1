"""Offline Pareto-optimal reference paths (seed 000 eq. 1): ρ* = argmin Σ_j λ_j J_j[ρ].

Each UAV j flies a path ρ_j over the 8-connected grid of cell centres, from its start cell
to its goal cell. Its objective is

    J_j = risk_j + w_len · length_j + w_sep · Σ_{i≠j} S_ij,

with ``risk_j = ∫ h ds`` (``-log`` of its survival probability, :mod:`.risk`), ``length_j``
in cells, and the separation term ``S_ij = Σ_{a∈ρ_i} Σ_{b∈ρ_j} exp(-|a-b|² / r_s²)``, which
is large when two paths come close (symmetric: ``S_ij = S_ji``). Then

    Φ = Σ_j λ_j J_j = Σ_j λ_j (risk_j + w_len length_j) + w_sep Σ_{i<j} (λ_i + λ_j) S_ij,

and ρ_j's part of Φ, the others fixed, is a shortest path with a cost per cell entered:
each UAV's exact best response is one Dijkstra search (:func:`best_response`). Taking
best responses in turn never increases Φ, so :func:`pareto_paths` stops at a point where
no UAV alone can lower it (a local optimum of eq. 1, not necessarily the global one). The
λ sweep (:func:`pareto_front`) keeps the non-dominated objective vectors: the Pareto front.

Cells are 0-based ``(x, y)``; grids have shape ``(width, height)``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from uav_coop.planning.risk import FloatGrid, exposure

Cell = tuple[int, int]
Path = tuple[Cell, ...]
NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


@dataclass(frozen=True)
class ParetoConfig:
    """Weights of J_j (see the module) and the search's limits."""

    length_weight: float = 0.05  # w_len: cost per cell flown, beside the risk exposure
    separation_weight: float = 0.05  # w_sep
    separation_range: float = 2.0  # r_s, cells
    max_rounds: int = 30  # best-response rounds at most

    def __post_init__(self) -> None:
        for name in ("length_weight", "separation_weight"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number >= 0, got {value}")
        if not (self.separation_range > 0 and math.isfinite(self.separation_range)):
            raise ValueError(f"separation_range must be a positive finite number, got {self.separation_range}")
        if self.max_rounds < 1:
            raise ValueError(f"max_rounds must be at least 1, got {self.max_rounds}")


@dataclass(frozen=True)
class TransitProblem:
    """Where each UAV starts and must arrive, over a hazard-rate grid (1/cell)."""

    hazard: FloatGrid
    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]

    def __post_init__(self) -> None:
        width, height = self.hazard.shape
        if len(self.starts) != len(self.goals) or not self.starts:
            raise ValueError(f"need one goal per start, got {len(self.starts)} starts and {len(self.goals)} goals")
        for kind, cells in (("starts", self.starts), ("goals", self.goals)):
            for k, (x, y) in enumerate(cells):
                if not (0 <= x < width and 0 <= y < height):
                    raise ValueError(f"{kind}[{k}]: cell {(x, y)} is outside the {width}x{height} grid")
        if not np.all(np.isfinite(self.hazard)) or np.any(self.hazard < 0):
            raise ValueError("hazard must be finite and >= 0 everywhere")

    @property
    def n(self) -> int:
        return len(self.starts)


@dataclass
class ParetoSolution:
    """The paths for one λ and their objectives; ``potentials`` is Φ after each round."""

    lambdas: tuple[float, ...]
    paths: tuple[Path, ...]
    objectives: tuple[float, ...]  # J_j
    risk: tuple[float, ...]
    length: tuple[float, ...]
    separation: tuple[float, ...]  # Σ_{i≠j} S_ij
    potential: float  # Φ = Σ λ_j J_j
    potentials: list[float] = field(default_factory=list)

    @property
    def survival(self) -> tuple[float, ...]:
        return tuple(math.exp(-r) for r in self.risk)


def _kernel(config: ParetoConfig) -> NDArray[np.float64]:
    reach = math.ceil(3 * config.separation_range)  # exp(-9) beyond: negligible, and cut off
    offsets = np.arange(-reach, reach + 1, dtype=float)
    d2 = offsets[:, None] ** 2 + offsets[None, :] ** 2
    return np.exp(-d2 / config.separation_range**2)


def proximity(shape: tuple[int, int], path: Path, config: ParetoConfig) -> FloatGrid:
    """``K(b) = Σ_{a∈path} exp(-|a-b|² / r_s²)`` at every cell ``b`` (the kernel cut off at
    3 r_s), so that ``S_ij = Σ_{b∈ρ_j} K_i(b)``."""
    mask = np.zeros(shape)
    for x, y in set(path):
        mask[x, y] = 1.0
    from scipy import ndimage  # SciPy's parts are imported where they are used: a node that never plans saves 0.4 s

    return np.asarray(ndimage.convolve(mask, _kernel(config), mode="constant", cval=0.0), dtype=float)


def path_length(path: Path) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(path))


class _Planner:
    """One problem's fixed parts, built once: the grid graph's structure and each edge's
    risk + length cost, and a proximity grid per path seen (paths repeat across rounds)."""

    def __init__(self, problem: TransitProblem, config: ParetoConfig) -> None:
        self.problem, self.config = problem, config
        hazard = problem.hazard
        width, height = hazard.shape
        self.height = height
        index = np.arange(width * height).reshape(width, height)
        rows, cols, base = [], [], []
        for dx, dy in NEIGHBOURS:
            xs = slice(max(0, -dx), width - max(0, dx))
            ys = slice(max(0, -dy), height - max(0, dy))
            xt = slice(max(dx, 0), width + min(dx, 0))  # the sources moved by (dx, dy)
            yt = slice(max(dy, 0), height + min(dy, 0))
            step = math.hypot(dx, dy)
            # edge a→b: |ab| (h_a + h_b) / 2 + w_len |ab|, before λ_j and the cost of entering b
            base.append((step * (0.5 * (hazard[xs, ys] + hazard[xt, yt]) + config.length_weight)).ravel())
            rows.append(index[xs, ys].ravel())
            cols.append(index[xt, yt].ravel())
        from scipy.sparse import csr_matrix

        n = width * height
        graph = csr_matrix((np.concatenate(base), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
        self.indices, self.indptr, self.base = graph.indices, graph.indptr, graph.data
        self._near: dict[Path, FloatGrid] = {}

    def near(self, path: Path) -> FloatGrid:
        grid = self._near.get(path)
        if grid is None:
            grid = self._near[path] = proximity(self.problem.hazard.shape, path, self.config)
        return grid

    def entry(self, j: int, paths: Sequence[Path], lambdas: Sequence[float]) -> FloatGrid:
        """The cost of entering each cell for UAV j: its part of the separation terms."""
        grid = np.zeros(self.problem.hazard.shape)
        for i, other in enumerate(paths):
            if i != j and other:
                grid += self.config.separation_weight * (lambdas[i] + lambdas[j]) * self.near(other)
        return grid

    def cost(self, path: Path, scale: float, entry: FloatGrid) -> float:
        """UAV j's part of Φ for ``path`` (up to a constant): what its Dijkstra minimises."""
        w = self.config.length_weight
        own = exposure(self.problem.hazard, list(path)) + w * path_length(path)
        return scale * own + float(sum(entry[c] for c in path[1:]))

    def best_response(self, j: int, paths: Sequence[Path], lambdas: Sequence[float]) -> tuple[Path, FloatGrid]:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        entry = self.entry(j, paths, lambdas)
        data = lambdas[j] * self.base + entry.ravel()[self.indices]
        n = len(self.indptr) - 1
        graph = csr_matrix((data, self.indices, self.indptr), shape=(n, n))
        height = self.height
        start, goal = self.problem.starts[j], self.problem.goals[j]
        source, target = start[0] * height + start[1], goal[0] * height + goal[1]
        _, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
        cells = [target]
        while cells[-1] != source:
            cells.append(int(pred[cells[-1]]))
        return tuple((c // height, c % height) for c in reversed(cells)), entry

    def evaluate(self, paths: Sequence[Path], lambdas: Sequence[float]) -> ParetoSolution:
        problem, config = self.problem, self.config
        risk = tuple(exposure(problem.hazard, list(p)) for p in paths)
        length = tuple(path_length(p) for p in paths)
        cells = [np.array(sorted(set(p))).T for p in paths]
        sep = tuple(
            sum(float(self.near(paths[i])[cells[j][0], cells[j][1]].sum()) for i in range(len(paths)) if i != j)
            for j in range(len(paths))
        )
        objectives = tuple(
            risk[j] + config.length_weight * length[j] + config.separation_weight * sep[j] for j in range(len(paths))
        )
        potential = sum(lam * obj for lam, obj in zip(lambdas, objectives, strict=True))
        return ParetoSolution(tuple(lambdas), tuple(paths), objectives, risk, length, sep, potential)


def evaluate(
    problem: TransitProblem, paths: Sequence[Path], lambdas: Sequence[float], config: ParetoConfig
) -> ParetoSolution:
    """Objectives J_j and Φ of given paths (the module's definitions)."""
    return _Planner(problem, config).evaluate(paths, lambdas)


def best_response(
    problem: TransitProblem, j: int, paths: Sequence[Path], lambdas: Sequence[float], config: ParetoConfig
) -> Path:
    """UAV ``j``'s path that minimises Φ with the others' ``paths`` fixed (exact: Dijkstra
    on the 8-connected grid; ``paths[j]`` itself is ignored)."""
    return _Planner(problem, config).best_response(j, paths, lambdas)[0]


def pareto_paths(
    problem: TransitProblem, lambdas: Sequence[float], config: ParetoConfig | None = None
) -> ParetoSolution:
    """ρ* for one λ (eq. 1) by best responses in turn, from every UAV's own cheapest path
    (no teammates), until a round changes no path or ``max_rounds``. ``potentials`` holds Φ
    at the start and after each round."""
    config = config or ParetoConfig()
    if len(lambdas) != problem.n or not all(lam > 0 and math.isfinite(lam) for lam in lambdas):
        raise ValueError(f"need {problem.n} Pareto coefficients λ_j > 0, got {list(lambdas)}")
    planner = _Planner(problem, config)
    nobody: list[Path] = [() for _ in range(problem.n)]
    paths = [planner.best_response(j, nobody, lambdas)[0] for j in range(problem.n)]
    potentials = [planner.evaluate(paths, lambdas).potential]
    for _ in range(config.max_rounds):
        changed = False
        for j in range(problem.n):
            new, entry = planner.best_response(j, paths, lambdas)
            # take an equal-cost alternative only if it is cheaper: no cycling on ties
            if (
                new != paths[j]
                and planner.cost(new, lambdas[j], entry) < planner.cost(paths[j], lambdas[j], entry) - 1e-12
            ):
                paths[j] = new
                changed = True
        potentials.append(planner.evaluate(paths, lambdas).potential)
        if not changed:
            break
    solution = planner.evaluate(paths, lambdas)
    solution.potentials = potentials
    return solution


def dominates(a: Sequence[float], b: Sequence[float], tol: float = 1e-9) -> bool:
    """``a`` is no worse than ``b`` in every objective and better in one (minimisation)."""
    return all(x <= y + tol for x, y in zip(a, b, strict=True)) and any(x < y - tol for x, y in zip(a, b, strict=True))


def lambda_sweep(n: int, count: int, seed: int = 0) -> list[tuple[float, ...]]:
    """``count`` Pareto coefficient vectors for ``n`` UAVs, each summing to 1: evenly spaced
    for two UAVs, else the uniform vector and seeded Dirichlet draws."""
    if n < 1 or count < 1:
        raise ValueError(f"need n >= 1 and count >= 1, got n={n}, count={count}")
    if n == 1:
        return [(1.0,)]
    if n == 2:
        return [(float(t), 1.0 - float(t)) for t in np.linspace(0.05, 0.95, count)]
    rng = np.random.default_rng(seed)
    out = [tuple([1.0 / n] * n)]
    out += [tuple(float(v) for v in rng.dirichlet(np.ones(n))) for _ in range(count - 1)]
    return out


def pareto_front(
    problem: TransitProblem, lambda_sets: Sequence[Sequence[float]], config: ParetoConfig | None = None
) -> tuple[list[ParetoSolution], list[ParetoSolution]]:
    """Solve eq. 1 for each λ; returns ``(front, all)``: the solutions whose objective
    vectors no other solution dominates (each objective vector once), and every solution."""
    solutions = [pareto_paths(problem, lam, config) for lam in lambda_sets]
    front: list[ParetoSolution] = []
    for s in solutions:
        if any(dominates(o.objectives, s.objectives) for o in solutions):
            continue
        if any(np.allclose(f.objectives, s.objectives, rtol=0, atol=1e-9) for f in front):
            continue
        front.append(s)
    return front, solutions
