"""Physical lower bounds on search time, reported beside every result.

* **Oracle makespan** — the targets are known; each is assigned to a vehicle and each
  vehicle visits its targets in the best order; travel times are exact shortest paths under
  the mission's kinematics (one cell per step, turns within ±135°, staying on the grid),
  computed by breadth-first search over states ``(cell, heading)``. Any mission that finds
  every target is one such assignment and order, so its step count can only be larger.
* **Coverage-rate bound** — for a target distribution ``p_i`` per target: by step ``t`` the
  team has sensed at most ``m (t + 1)`` cells, all with reach time ``<= t``, so
  ``P(T_all <= t) <= min_i F_i(t)`` with ``F_i(t)`` the largest mass of ``p_i`` such a set
  can hold, and ``E[min(T_all, k_max)] >= Σ_{t<k_max} (1 - min_i F_i(t))``. ``F_i`` is
  computed exactly for that relaxed set (top ``m (t + 1)`` cells of ``p_i`` among those
  reachable by ``t``), which can only over-estimate the true coverable mass, so the bound
  stays valid.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from functools import cache, lru_cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy.sparse import csr_array

from uav_coop.search.kinematics import HEADING_VECTORS, MAX_TURN, N_HEADINGS, Cell
from uav_coop.search.maps import FloatGrid

#: Exact enumeration of assignments and orders grows as m^n · n!; past this, no oracle.
MAX_ORACLE_TARGETS = 7


def _state_index(cell: Cell, heading: int, width: int, height: int) -> int:
    return (heading * width + cell[0]) * height + cell[1]


@lru_cache(maxsize=8)
def state_graph(width: int, height: int) -> csr_array:
    """Directed graph over states ``(heading, x, y)``: an edge per admissible move."""
    xs, ys = np.meshgrid(np.arange(width), np.arange(height), indexing="ij")
    rows, cols = [], []
    for h in range(N_HEADINGS):
        src = (h * width + xs) * height + ys
        for turn in range(-MAX_TURN, MAX_TURN + 1):
            nh = (h + turn) % N_HEADINGS
            dx, dy = HEADING_VECTORS[nh]
            nx, ny = xs + dx, ys + dy
            ok = (nx >= 0) & (nx < width) & (ny >= 0) & (ny < height)
            rows.append(src[ok])
            cols.append(((nh * width + nx) * height + ny)[ok])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    n = N_HEADINGS * width * height
    from scipy.sparse import csr_array  # scipy.sparse and csgraph are imported where a graph is built: 0.25 s

    return csr_array((np.ones(r.size), (r, c)), shape=(n, n))


def travel_times(
    sources: Sequence[tuple[Cell, int]], width: int, height: int, limit: float = math.inf
) -> NDArray[np.float64]:
    """Exact step counts from each source state to every state: shape ``(len(sources), 8, W, H)``
    (``inf`` where unreachable, or farther than ``limit``)."""
    idx = [_state_index(c, h, width, height) for c, h in sources]
    from scipy.sparse.csgraph import dijkstra

    dist = dijkstra(state_graph(width, height), unweighted=True, indices=idx, limit=limit)
    return np.asarray(dist).reshape(len(sources), N_HEADINGS, width, height)


@lru_cache(maxsize=32)
def _start_times(starts: tuple[tuple[Cell, int], ...], width: int, height: int) -> NDArray[np.float64]:
    """:func:`travel_times` from the team's start states, cached: a Monte Carlo study keeps
    the team and moves only the targets."""
    times = travel_times(starts, width, height)
    times.setflags(write=False)
    return times


def reach_times(starts: Sequence[tuple[Cell, int]], width: int, height: int) -> FloatGrid:
    """Earliest step at which any vehicle can stand on each cell, shape (W, H)."""
    reach: FloatGrid = _start_times(tuple(starts), width, height).min(axis=(0, 1))
    return reach


def oracle_makespan(starts: Sequence[tuple[Cell, int]], targets: Sequence[Cell], width: int, height: int) -> int | None:
    """Smallest number of steps after which every target can have been visited, over all
    assignments of targets to vehicles and visiting orders, under the exact kinematics.
    ``None`` when there are more than :data:`MAX_ORACLE_TARGETS` targets.

    Exact: the legs between targets are searched only up to the makespan of one feasible
    solution (each target to its own vehicle, bottleneck-optimal), since no leg of an
    optimal solution can be longer."""
    n, m = len(targets), len(starts)
    if n == 0:
        return 0
    if n > MAX_ORACLE_TARGETS:
        return None
    tx = [t[0] for t in targets]
    ty = [t[1] for t in targets]
    # first[v, j, h]: vehicle v's start → target j arriving with heading h.
    first = _start_times(tuple(starts), width, height)[:, :, tx, ty].transpose(0, 2, 1)
    single = first.min(axis=2)  # (m, n)
    upper = _bottleneck_assignment(single) if m >= n else math.inf
    # leg[j, h, k, h2]: target j with heading h → target k with heading h2. A leg from j
    # starts no earlier than the first arrival at j, so only legs up to `upper - earliest`
    # can matter; a target that no other target is that close to needs no search at all.
    leg = np.full((n, N_HEADINGS, n, N_HEADINGS), math.inf)
    earliest = single.min(axis=0)
    for j, t in enumerate(targets):
        budget = upper - earliest[j]
        if not any(k != j and max(abs(t[0] - o[0]), abs(t[1] - o[1])) <= budget for k, o in enumerate(targets)):
            continue
        times = travel_times([(t, h) for h in range(N_HEADINGS)], width, height, limit=budget)
        leg[j] = times[:, :, tx, ty].transpose(0, 2, 1)

    @cache
    def best_route(v: int, subset: frozenset[int]) -> float:
        best = math.inf
        for order in itertools.permutations(sorted(subset)):
            arrive = first[v, order[0]]
            for a, b in itertools.pairwise(order):
                arrive = (arrive[:, None] + leg[a, :, b, :]).min(axis=0)
            best = min(best, float(arrive.min()))
        return best

    best_makespan = math.inf
    for assignment in itertools.product(range(m), repeat=n):
        makespan = 0.0
        for v in set(assignment):
            subset = frozenset(j for j in range(n) if assignment[j] == v)
            makespan = max(makespan, best_route(v, subset))
            if makespan >= best_makespan:
                break
        best_makespan = min(best_makespan, makespan)
    return int(best_makespan) if math.isfinite(best_makespan) else None


def _bottleneck_assignment(cost: NDArray[np.float64]) -> float:
    """Smallest possible largest entry over assignments of distinct rows to all columns."""
    from scipy.optimize import linear_sum_assignment

    for threshold in np.unique(cost):
        feasible = np.where(cost <= threshold, 0.0, 1.0)
        rows, cols = linear_sum_assignment(feasible)
        if feasible[rows, cols].sum() == 0:
            return float(threshold)
    return math.inf


def coverage_bound(
    starts: Sequence[tuple[Cell, int]],
    distributions: Sequence[FloatGrid],
    k_max: int,
    width: int,
    height: int,
) -> float:
    """Lower bound on ``E[min(T_all, k_max)]`` for independent targets with the given
    cell distributions (each shape (W, H), summing to 1): ``Σ_{t<k_max} (1 - min_i F_i(t))``."""
    reach = reach_times(starts, width, height)
    m = len(starts)
    t = np.arange(k_max)
    covered = np.ones(k_max)
    for p in distributions:
        flat = p.ravel()
        nz = np.flatnonzero(flat > 0)
        order = nz[np.argsort(-flat[nz], kind="stable")]
        mass = flat[order]
        r = reach.ravel()[order]
        reachable = r[None, :] <= t[:, None]
        rank = np.cumsum(reachable, axis=1)
        take = reachable & (rank <= (m * (t + 1))[:, None])
        covered = np.minimum(covered, (take * mass[None, :]).sum(axis=1))
    return float(np.clip(1.0 - covered, 0.0, 1.0).sum())


def round_half_up(value: NDArray[np.float64]) -> NDArray[np.int64]:
    return np.floor(value + 0.5).astype(np.int64)


def ring_cells(centre: Cell, radius: float, angles: NDArray[np.float64]) -> NDArray[np.int64]:
    """Cells at ``radius`` from ``centre`` in directions ``angles`` (radians), shape (n, 2):
    how the Monte Carlo study places a true target ``u·v`` from its peak centre."""
    xs = round_half_up(centre[0] + radius * np.cos(angles))
    ys = round_half_up(centre[1] + radius * np.sin(angles))
    return np.stack([xs, ys], axis=1)


def ring_distribution(centre: Cell, radius: float, width: int, height: int, n_angles: int = 7200) -> FloatGrid:
    """The Monte Carlo target distribution: direction uniform over those that land on the
    grid, discretised over ``n_angles`` equally spaced directions. Shape (W, H)."""
    cells = ring_cells(centre, radius, np.linspace(0.0, 2 * math.pi, n_angles, endpoint=False))
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
    p = np.zeros((width, height))
    np.add.at(p, (cells[ok, 0], cells[ok, 1]), 1.0)
    p /= p.sum()
    return p


def prior_distributions(components: NDArray[np.float64]) -> list[FloatGrid]:
    """Each prior peak normalised into a target distribution (for a single scenario run)."""
    return [c / c.sum() for c in components]
