"""Minimal-risk paths by graph cuts (seed 000 §4: "the graph cuts minimization method").

The seed names the method but not its graph. This is the planar-duality formulation (Ford
and Fulkerson): a path across the map, between two points A and B on its border, runs
along the corners of the grid cells and splits the cells into the side of the border arc
from A to B and the side of the arc from B to A. With each cell tied to its neighbours by
the cost of the corner-lattice edge between them, and the cells along each arc tied to the
source or the sink by the cost of their border edge, a minimum s-t cut is a cheapest
A→B path and its value is that path's cost. So the cut is exact, and :func:`exact_path`
(Dijkstra over the same corner lattice and the same costs) is its reference.

Corner ``(i, j)`` is the corner at ``x = i - 1/2``, ``y = j - 1/2`` of cell ``(i, j)``
(0-based cells, corners ``0..W`` by ``0..H``). A lattice edge of length 1 costs
``scale · (h + w_len)``, with ``h`` the mean hazard of the cells on its two sides (the one
cell on the border). SciPy's max-flow takes integer capacities: costs are counted in units
of ``1 / QUANTUM``, and both solvers use the same integers, so their costs agree exactly.
"""

from __future__ import annotations

import heapq
import itertools
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra, maximum_flow

from uav_coop.planning.risk import FloatGrid

Corner = tuple[int, int]
QUANTUM = 10_000  # cost units per unit of cost: capacities are integers
IntGrid = NDArray[np.int64]


@dataclass(frozen=True)
class LatticePath:
    """A path along cell corners, its cost (in cost units and as integers) and how it was found."""

    corners: tuple[Corner, ...]
    cost: float
    cost_units: int
    method: str


@dataclass(frozen=True)
class CornerLattice:
    """Integer costs of every corner-lattice edge: ``horizontal[i, j]`` joins corners
    ``(i, j)``–``(i + 1, j)`` (shape ``(W, H + 1)``), ``vertical[i, j]`` joins
    ``(i, j)``–``(i, j + 1)`` (shape ``(W + 1, H)``)."""

    horizontal: IntGrid
    vertical: IntGrid

    @classmethod
    def from_hazard(cls, hazard: FloatGrid, scale: float = 1.0, length_weight: float = 0.05) -> CornerLattice:
        if not scale > 0 or length_weight < 0:
            raise ValueError(f"need scale > 0 and length_weight >= 0, got {scale}, {length_weight}")
        h = np.asarray(hazard, dtype=float)
        below = np.pad(h, ((0, 0), (1, 0)), mode="edge")  # cell under each horizontal edge
        above = np.pad(h, ((0, 0), (0, 1)), mode="edge")  # and over it (the border: itself)
        left = np.pad(h, ((1, 0), (0, 0)), mode="edge")
        right = np.pad(h, ((0, 1), (0, 0)), mode="edge")

        def units(cost: FloatGrid) -> IntGrid:
            return np.maximum(1, np.rint(cost * QUANTUM)).astype(np.int64)

        return cls(
            units(scale * (0.5 * (below + above) + length_weight)),
            units(scale * (0.5 * (left + right) + length_weight)),
        )

    @property
    def size(self) -> tuple[int, int]:
        width, h1 = self.horizontal.shape
        return width, h1 - 1

    def edge_units(self, a: Corner, b: Corner) -> int:
        (ax, ay), (bx, by) = sorted((a, b))
        if ay == by and bx == ax + 1:
            return int(self.horizontal[ax, ay])
        if ax == bx and by == ay + 1:
            return int(self.vertical[ax, ay])
        raise ValueError(f"corners {a} and {b} are not neighbours")

    def path_units(self, corners: tuple[Corner, ...]) -> int:
        return sum(self.edge_units(a, b) for a, b in itertools.pairwise(corners))


def _perimeter(width: int, height: int, corner: Corner) -> int:
    """Position of a border corner along the border, counter-clockwise from (0, 0)."""
    x, y = corner
    if y == 0:
        return x
    if x == width:
        return width + y
    if y == height:
        return width + height + (width - x)
    if x == 0:
        return 2 * width + height + (height - y)
    raise ValueError(f"corner {corner} is not on the border of the {width}x{height} grid")


def _check(lattice: CornerLattice, a: Corner, b: Corner) -> tuple[Corner, Corner]:
    """``a`` and ``b`` as plain int corners on the border; ``ValueError`` naming the bad one."""
    width, height = lattice.size
    out = []
    for name, c in (("start", a), ("goal", b)):
        corner = (int(c[0]), int(c[1]))
        if not (0 <= corner[0] <= width and 0 <= corner[1] <= height):
            raise ValueError(f"{name} corner {corner} is outside the corners of the {width}x{height} grid")
        if 0 < corner[0] < width and 0 < corner[1] < height:
            raise ValueError(f"{name} corner {corner} is not on the border of the {width}x{height} grid")
        out.append(corner)
    if out[0] == out[1]:
        raise ValueError(f"start and goal are the same corner {out[0]}")
    return out[0], out[1]


def exact_path(lattice: CornerLattice, a: Corner, b: Corner) -> LatticePath:
    """The cheapest corner path from ``a`` to ``b`` (Dijkstra): the cut's reference."""
    a, b = _check(lattice, a, b)
    width, height = lattice.size
    cols = height + 1
    corner = np.arange((width + 1) * cols).reshape(width + 1, cols)
    # horizontal edges (i, j)-(i + 1, j) and vertical ones (i, j)-(i, j + 1), both ways
    u = np.concatenate([corner[:-1, :].ravel(), corner[:, :-1].ravel()])
    v = np.concatenate([corner[1:, :].ravel(), corner[:, 1:].ravel()])
    w = np.concatenate([lattice.horizontal.ravel(), lattice.vertical.ravel()]).astype(float)
    n = (width + 1) * cols
    graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))), shape=(n, n))
    source, target = a[0] * cols + a[1], b[0] * cols + b[1]
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    nodes = [target]
    while nodes[-1] != source:
        nodes.append(int(pred[nodes[-1]]))
    corners = tuple((k // cols, k % cols) for k in reversed(nodes))
    units = round(dist[target])
    return LatticePath(corners, units / QUANTUM, units, "dijkstra")


def cut_path(lattice: CornerLattice, a: Corner, b: Corner) -> LatticePath:
    """The cheapest corner path from ``a`` to ``b`` as a minimum s-t cut (SciPy's Dinic
    max-flow) between the cells along the border arc a→b and those along b→a."""
    a, b = _check(lattice, a, b)
    width, height = lattice.size
    s, t = width * height, width * height + 1
    perimeter = 2 * (width + height)
    pa, pb = _perimeter(width, height, a), _perimeter(width, height, b)
    span = (pb - pa) % perimeter

    def cell(i: int, j: int) -> int:
        return i * height + j

    index = np.arange(width * height).reshape(width, height)
    # Neighbouring cells, tied both ways by the lattice edge between them: (i, j - 1)|(i, j)
    # across horizontal edge (i, j), and (i - 1, j)|(i, j) across vertical edge (i, j).
    one_side = np.concatenate([index[:, :-1].ravel(), index[:-1, :].ravel()])
    other_side = np.concatenate([index[:, 1:].ravel(), index[1:, :].ravel()])
    inner = np.concatenate([lattice.horizontal[:, 1:height].ravel(), lattice.vertical[1:width, :].ravel()])
    rows: list[int] = []  # the border's terminal links
    cols: list[int] = []
    caps: list[int] = []

    def link(u: int, v: int, c: int) -> None:
        rows.append(u)
        cols.append(v)
        caps.append(c)

    border: list[tuple[Corner, Corner, int, int]] = []  # (corner, corner, cell, units)
    for i in range(width):
        for j in (0, height):
            c = int(lattice.horizontal[i, j])
            border.append(((i, j), (i + 1, j), cell(i, 0 if j == 0 else height - 1), c))
    for i in (0, width):
        for j in range(height):
            c = int(lattice.vertical[i, j])
            border.append(((i, j), (i, j + 1), cell(0 if i == 0 else width - 1, j), c))
    arc_ab: dict[tuple[Corner, Corner], bool] = {}
    for c0, c1, px, c in border:
        first = min(_perimeter(width, height, c0), _perimeter(width, height, c1))
        last = max(_perimeter(width, height, c0), _perimeter(width, height, c1))
        start = last if last - first > 1 else first  # the edge that closes the loop at (0, 0)
        on_ab = (start - pa) % perimeter < span
        arc_ab[(c0, c1)] = on_ab
        if on_ab:
            link(s, px, c)
        else:
            link(px, t, c)
    n = width * height + 2
    all_rows = np.concatenate([one_side, other_side, np.array(rows, dtype=np.int64)])
    all_cols = np.concatenate([other_side, one_side, np.array(cols, dtype=np.int64)])
    all_caps = np.concatenate([inner, inner, np.array(caps, dtype=np.int64)]).astype(np.int32)
    capacity = csr_matrix((all_caps, (all_rows, all_cols)), shape=(n, n))
    capacity.sum_duplicates()
    if capacity.data.size and int(capacity.data.max()) > np.iinfo(np.int32).max // 4:
        raise ValueError("edge costs too large for integer capacities: lower scale")
    result = maximum_flow(capacity, s, t)
    residual = capacity - result.flow
    residual.data[residual.data < 0] = 0
    residual.eliminate_zeros()
    reached = np.zeros(n, dtype=bool)
    reached[breadth_first_order(residual, s, directed=True, return_predecessors=False)] = True

    side = reached[: width * height].reshape(width, height)
    cut: list[tuple[Corner, Corner]] = []
    for i, j in zip(*np.nonzero(side[:, :-1] != side[:, 1:]), strict=True):  # across horizontal edge (i, j + 1)
        cut.append(((int(i), int(j) + 1), (int(i) + 1, int(j) + 1)))
    for i, j in zip(*np.nonzero(side[:-1, :] != side[1:, :]), strict=True):  # across vertical edge (i + 1, j)
        cut.append(((int(i) + 1, int(j)), (int(i) + 1, int(j) + 1)))
    for c0, c1, px, _ in border:
        if arc_ab[(c0, c1)] != bool(reached[px]):  # a cell cut off from its own arc's terminal
            cut.append((c0, c1))
    corners = _trace(cut, a, b)
    units = lattice.path_units(corners)
    if units != int(result.flow_value):
        raise AssertionError(f"traced cut costs {units}, the flow {result.flow_value}: not a single contour")
    return LatticePath(corners, units / QUANTUM, units, "graph cut")


def _trace(edges: list[tuple[Corner, Corner]], a: Corner, b: Corner) -> tuple[Corner, ...]:
    """The a→b path through the cut's edges. The cut between the two arcs is one contour
    (corners where four cut edges meet aside), so the fewest-edges walk from a to b along
    it is the contour itself."""
    nbrs: dict[Corner, list[Corner]] = defaultdict(list)
    for u, v in edges:
        nbrs[u].append(v)
        nbrs[v].append(u)
    # Dijkstra on unit lengths over the cut edges: no detours round degree-4 corners.
    best = {a: 0}
    prev: dict[Corner, Corner] = {}
    heap = [(0, a)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == b:
            break
        if d > best[u]:
            continue
        for v in nbrs[u]:
            if d + 1 < best.get(v, 1 << 60):
                best[v] = d + 1
                prev[v] = u
                heapq.heappush(heap, (d + 1, v))
    if b not in best:
        raise AssertionError("the cut does not join the start to the goal")
    path = [b]
    while path[-1] != a:
        path.append(prev[path[-1]])
    return tuple(reversed(path))
