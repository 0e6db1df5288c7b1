"""Prior information map, sensor update, map flattening and distance functions (seed 001).

Arrays are ``float64`` of shape ``(W, H)`` indexed ``[x, y]`` with 0-based cells (see
:mod:`uav_coop.search.kinematics`); distances are in cells.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop.search import compiled
from uav_coop.search.kinematics import Cell

FloatGrid = NDArray[np.float64]
BoolGrid = NDArray[np.bool_]


@dataclass(frozen=True)
class Peak:
    """One Gaussian peak of the prior map: centre cell (0-based), height ``c``, width ``v``."""

    centre: Cell
    height: float
    width: float


def peak_field(peak: Peak, width: int, height: int) -> FloatGrid:
    """One term of seed 001 eq. 2: ``c * exp(-||x - x̄||² / v²)`` over the grid, shape (W, H).

    The OCR of eq. 2 loses the denominator; we read it as ``v²`` (the alternative reading
    ``2 v²`` only widens every peak by √2). docs/seed001.md states this choice.
    """
    xs = np.arange(width, dtype=np.float64)[:, None] - peak.centre[0]
    ys = np.arange(height, dtype=np.float64)[None, :] - peak.centre[1]
    return peak.height * np.exp(-(xs**2 + ys**2) / peak.width**2)


def prior_map(peaks: Sequence[Peak], width: int, height: int) -> FloatGrid:
    """Seed 001 eq. 2: ``Mp(x, 0) = Σ_i c_i exp(-||x - x̄_i||² / v_i²)``, shape (W, H)."""
    total = np.zeros((width, height))
    for peak in peaks:
        total += peak_field(peak, width, height)
    return total


def distance_function(sites: BoolGrid) -> FloatGrid:
    """Seed 001 eq. 10: ``D(x) = min_s ||x - s||`` over the ``True`` cells of ``sites``.

    An exact Euclidean distance transform, shape (W, H), in cells: on grids below
    :data:`~uav_coop.search.compiled.MIN_CELLS`, :func:`small_edt` (NumPy); above, compiled
    (:func:`uav_coop.search.compiled.edt`), or SciPy's without numba. All give the same
    floats (the square root of the same integer). ``sites`` must hold at least one ``True``
    cell.
    """
    if not sites.any():
        raise ValueError("distance function needs at least one visited site")
    if sites.size < compiled.MIN_CELLS:
        return small_edt(sites)
    if compiled.ENABLED:
        return compiled.edt(sites)
    from scipy import ndimage  # imported here: 0.5 s that a process which never needs it saves

    return np.asarray(ndimage.distance_transform_edt(~sites), dtype=np.float64)


def small_edt(sites: BoolGrid) -> FloatGrid:
    """Seed 001 eq. 10 in two exact integer passes, shape (W, H), for small grids (it holds
    a W x W x H array): ``g(x, y)``, the steps along column x to its nearest site, then
    ``D(x, y)² = min_x' (x - x')² + g(x', y)²``. No SciPy: a UAV node that plans on a small
    grid starts half a second sooner. ``sites`` must hold at least one ``True`` cell."""
    width, height = sites.shape
    none = width * width + height * height  # above any squared distance on the grid
    ys = np.arange(height, dtype=np.int64)[None, :]
    before = np.maximum.accumulate(np.where(sites, ys, -none), axis=1)
    after = np.minimum.accumulate(np.where(sites, ys, 2 * none)[:, ::-1], axis=1)[:, ::-1]
    steps = np.minimum(ys - before, after - ys)
    column = np.where(steps < none, steps * steps, none)  # a column without a site: never the nearest
    xs = np.arange(width, dtype=np.int64)
    across = (xs[:, None] - xs[None, :]) ** 2
    squared = (across[:, :, None] + column[None, :, :]).min(axis=1)
    distances: FloatGrid = np.sqrt(squared.astype(np.float64))
    return distances


class DistanceTable:
    """Exact distances from one cell to every cell, as slices of one radial table.

    ``table[W-1+dx, H-1+dy] = sqrt(dx² + dy²)``, so the distance grid from cell ``s`` is a
    view. ``lower(d, cells)`` lowers ``d`` to the distance to ``cells`` in place, exactly
    as an EDT over the union would (same float values: both take the square root of the
    same integer); it is the cheap way to add a few sites to a distance function.
    """

    #: Adding more sites than this at once costs more than one EDT (an EDT costs some
    #: 50-80 ns per cell, one slice-minimum about 1 ns per cell, whatever the grid size).
    EDT_BREAK_EVEN = 48
    #: Largest gather (sites x cells) done at once; beyond it, one slice at a time.
    MAX_GATHER = 1 << 21

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height
        dx = np.arange(-(width - 1), width, dtype=np.float64)[:, None]
        dy = np.arange(-(height - 1), height, dtype=np.float64)[None, :]
        self.table: FloatGrid = np.sqrt(dx**2 + dy**2)
        # _windows[a, b] is table[a : a + W, b : b + H], a view (no copy).
        self._windows = np.lib.stride_tricks.sliding_window_view(self.table, (width, height))

    def from_cell(self, cell: Cell) -> FloatGrid:
        x0, y0 = self.width - 1 - cell[0], self.height - 1 - cell[1]
        return self.table[x0 : x0 + self.width, y0 : y0 + self.height]

    def lower(self, d: FloatGrid, cells: Iterable[Cell]) -> None:
        cells = list(cells)
        if len(cells) <= 2 or len(cells) * self.width * self.height > self.MAX_GATHER:
            for c in cells:
                np.minimum(d, self.from_cell(c), out=d)
            return
        # One gather of every cell's window and one reduction beat a call per cell.
        xs = np.array([self.width - 1 - c[0] for c in cells])
        ys = np.array([self.height - 1 - c[1] for c in cells])
        np.minimum(d, self._windows[xs, ys].min(axis=0), out=d)


class SearchBelief:
    """What a vehicle knows of the search area: seed 001's surrogate map ``Mp(k)``.

    Kept as its parts so that the expanded maps of MPPP are exact: ``Mp(k) =
    mask(k) ⊙ Σ_{i not found} peak_i``, where ``mask`` is 0 on cells sensed empty (the
    sensor matrix of eq. 5 accumulated) and a found target's whole peak is removed (ideal
    map flattening). ``visited`` holds every sensed cell, the sites of eq. 10.
    """

    def __init__(self, peaks: Sequence[Peak], width: int, height: int) -> None:
        self.width = width
        self.height = height
        self.peaks = tuple(peaks)
        self.components: NDArray[np.float64] = (
            np.stack([peak_field(p, width, height) for p in self.peaks]) if self.peaks else np.zeros((0, width, height))
        )
        self.cleared: BoolGrid = np.zeros((width, height), dtype=bool)
        self.visited: BoolGrid = np.zeros((width, height), dtype=bool)
        #: Cells actually sensed (``visited`` also holds the cells :meth:`assume_visited` adds).
        self.sensed: BoolGrid = np.zeros((width, height), dtype=bool)
        self.found: NDArray[np.bool_] = np.zeros(len(self.peaks), dtype=bool)
        self._mp: FloatGrid | None = None
        self._distance: FloatGrid | None = None
        self._table = DistanceTable(width, height)
        self._pending_sites: list[Cell] = []
        self._remaining = list(range(len(self.peaks)))
        if compiled.ENABLED and width * height >= compiled.MIN_CELLS:
            compiled.warm_up()  # now, not inside the first step's deadline

    def copy(self) -> SearchBelief:
        other = SearchBelief.__new__(SearchBelief)
        other.width, other.height, other.peaks = self.width, self.height, self.peaks
        other.components = self.components  # read-only after construction
        other.cleared = self.cleared.copy()
        other.visited = self.visited.copy()
        other.sensed = self.sensed.copy()
        other.found = self.found.copy()
        other._mp = None if self._mp is None else self._mp.copy()
        other._distance = None if self._distance is None else self._distance.copy()
        other._table = self._table  # read-only
        other._pending_sites = list(self._pending_sites)
        other._remaining = list(self._remaining)
        return other

    # --- updates -------------------------------------------------------------------------
    def sense(self, cell: Cell, found_peak: int | None) -> None:
        """Seed 001 eq. 5 for one reading: ``Mp ← Mp ⊙ Ms``, then ideal map flattening.

        ``found_peak`` is ``None`` for reading 0 (no target: the cell's value drops to 0)
        or the index of the peak whose target stands on ``cell`` (reading 1: the value is
        kept by eq. 5 and then the whole peak is removed).
        """
        x, y = cell
        self.sensed[x, y] = True
        if not self.visited[x, y]:
            self.visited[x, y] = True
            self._pending_sites.append(cell)
        if found_peak is None:
            if not self.cleared[x, y]:
                self.cleared[x, y] = True
                if self._mp is not None:
                    self._mp[x, y] = 0.0
        else:
            self.flatten(found_peak)

    def assume_visited(self, cells: Iterable[Cell]) -> None:
        """Make ``cells`` sites of ``D`` without sensing them (``Mp`` is unchanged): cells a
        teammate out of contact is predicted to cover (OLFO). For a planning copy only."""
        for x, y in cells:
            if not self.visited[x, y]:
                self.visited[x, y] = True
                self._pending_sites.append((x, y))

    def flatten(self, peak_index: int) -> None:
        """Ideal map flattening: remove peak ``peak_index`` from ``Mp`` once its target is found."""
        if not self.found[peak_index]:
            self.found[peak_index] = True
            self._remaining = [i for i in self._remaining if i != peak_index]
            self._mp = None

    # --- views ---------------------------------------------------------------------------
    @property
    def remaining_peaks(self) -> list[int]:
        """Indices of peaks whose target is not yet found (``N_t`` of MPPP is their count)."""
        return self._remaining

    def prior(self, excluding: Iterable[int] = ()) -> FloatGrid:
        """``Mp(k)``, or MPPP's expanded prior map ``Mp^i`` with the ``excluding`` peaks
        deleted (seed 001 §4.1). Shape (W, H). Do not modify the returned array."""
        excluded = set(excluding)
        if not excluded:
            if self._mp is None:
                self._mp = self._masked_sum(self.remaining_peaks)
            return self._mp
        return self._masked_sum([i for i in self.remaining_peaks if i not in excluded])

    def _masked_sum(self, indices: Sequence[int]) -> FloatGrid:
        if not indices:
            return np.zeros((self.width, self.height))
        total: FloatGrid = self.components[list(indices)].sum(axis=0)
        total[self.cleared] = 0.0
        return total

    def distance(self, extra_sites: Iterable[Cell] = ()) -> FloatGrid:
        """Global distance function ``D`` (seed 001 eq. 10) or, with ``extra_sites`` (the
        planned trajectories of vehicles 1..i-1), the expanded ``D^i``. Shape (W, H), exact.

        ``D`` is kept up to date incrementally as cells are sensed; do not modify it."""
        d = self._base_distance()
        extra = [c for c in dict.fromkeys(extra_sites) if not self.visited[c[0], c[1]]]
        if not extra:
            return d
        if len(extra) > DistanceTable.EDT_BREAK_EVEN:
            sites = self.visited.copy()
            xs, ys = zip(*extra, strict=True)
            sites[list(xs), list(ys)] = True
            return distance_function(sites)
        expanded = d.copy()
        self._table.lower(expanded, extra)
        return expanded

    def lower_distance(self, d: FloatGrid, cells: Iterable[Cell]) -> None:
        """Lower the distance grid ``d`` (a copy of ``D`` or of an expanded ``D^i``) in place
        to include ``cells`` as sites."""
        extra = [c for c in dict.fromkeys(cells) if not self.visited[c[0], c[1]]]
        if len(extra) > DistanceTable.EDT_BREAK_EVEN:
            np.minimum(d, self.distance(extra), out=d)
        else:
            self._table.lower(d, extra)

    def _base_distance(self) -> FloatGrid:
        pending = self._pending_sites
        if self._distance is None or len(pending) > DistanceTable.EDT_BREAK_EVEN:
            self._distance = distance_function(self.visited)
        else:
            self._table.lower(self._distance, pending)
        self._pending_sites = []
        return self._distance

    def peak_at(self, cell: Cell, candidates: Iterable[int]) -> int | None:
        """The candidate peak contributing most to ``Mp`` at ``cell`` (the peak a vehicle
        heading for ``cell`` takes care of, MPPP); ties go to the lower index."""
        best, best_value = None, -1.0
        for i in candidates:
            value = float(self.components[i, cell[0], cell[1]])
            if value > best_value:
                best, best_value = i, value
        return best


def maxima(merit: FloatGrid) -> NDArray[np.intp]:
    """Flat indices (row-major over ``[x, y]``, ascending) of the cells where ``merit`` is largest."""
    flat = merit.ravel()
    return np.flatnonzero(flat == flat.max())


def nearest_of(candidates: NDArray[np.intp], shape: tuple[int, int], near: Sequence[Cell]) -> list[Cell]:
    """For each cell of ``near``, the candidate cell nearest to it (Euclidean; ties: the
    lowest index). ``candidates`` are flat indices into an array of ``shape``."""
    if candidates.size == 1:
        x, y = divmod(int(candidates[0]), shape[1])
        return [(x, y)] * len(near)
    xs, ys = np.divmod(candidates, shape[1])
    px = np.array([c[0] for c in near])[:, None]
    py = np.array([c[1] for c in near])[:, None]
    best = np.argmin((xs[None, :] - px) ** 2 + (ys[None, :] - py) ** 2, axis=1)  # first on ties
    return [(int(xs[k]), int(ys[k])) for k in best]


def argmax_cell(merit: FloatGrid, near: Cell) -> Cell:
    """Seed 001 eq. 9: the cell maximising ``merit``.

    Ties (common for ``D``, whose values are square roots of integers) go to the cell
    nearest to ``near`` (Euclidean), then to the lowest ``(x, y)`` in lexicographic order,
    so that the choice is deterministic and does not depend on array memory layout.
    """
    return nearest_of(maxima(merit), (merit.shape[0], merit.shape[1]), [near])[0]
