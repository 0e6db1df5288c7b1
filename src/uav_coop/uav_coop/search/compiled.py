"""Compiled hot paths of the search (numba), each with the NumPy/SciPy path it replaces.

Profiles of a 1000 × 1000 PPP step put 85–90 % of it in the Euclidean distance transform of
seed 001 eq. 10 (``maps.distance_function``). :func:`edt` computes it exactly, in integers,
by Meijster, Roerdink and Hesselink's two-pass algorithm ("A general algorithm for computing
distance transforms in linear time", 2000): a pass down every column for the distance to the
nearest site in that column, then for every row the lower envelope of the parabolas
``(x - i)² + g(i)²``. Every distance is ``sqrt`` of the same integer ``dx² + dy²`` that
``scipy.ndimage.distance_transform_edt`` takes the root of, so the two agree bit for bit
(``tests/core/test_compiled.py``) and every plan is the same with either.

:func:`nearest_maximum` is the negotiation's per-vehicle choice of PPP and MPPP (seed 001
eq. 9 and the ``"nearest"`` assignment) in one pass over the merit grid: at 50 × 50 that
choice was the largest part of a step after the EDT, a dozen small NumPy calls per vehicle.
It is used on grids below ``CHOICE_MAX_CELLS`` once a process asks for it (:func:`use_for_small_grids`:
the Monte Carlo workers, which fly many missions; a single small mission would not repay
numba's import). On big grids NumPy's vectorised maximum and comparison beat its branchy
loop (MPPP at 1000 × 1000 was 15 % slower with it), so they keep the NumPy path.

``UAV_COOP_COMPILED=0`` in the environment selects the SciPy path everywhere (as does a
machine without numba); the choice is read once, at import.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

#: numba is pinned in the workspace; the core still runs without it. It is imported only
#: when a grid big enough to gain from it first comes (importing it and loading the cached
#: machine code take some 0.7 s, which a process that plans on small grids never pays).
AVAILABLE: bool = importlib.util.find_spec("numba") is not None

#: Whether the compiled paths are used (numba present and not switched off).
ENABLED: bool = AVAILABLE and os.environ.get("UAV_COOP_COMPILED", "1") != "0"

#: Grids of fewer cells take SciPy's EDT: there it costs well under a millisecond, and the
#: compiled one's gain (about 3x, docs/benchmarks.md) would not repay its start-up in a
#: mission. 128 × 128 and up, a PPP step is mostly EDT.
MIN_CELLS = 128 * 128


#: Whether :func:`nearest_maximum` runs compiled on grids below ``CHOICE_MAX_CELLS`` (see
#: :func:`use_for_small_grids`).
SMALL_GRIDS: bool = False
#: Grids of this many cells and more keep NumPy's choice: its vectorised passes win there.
CHOICE_MAX_CELLS = 128 * 128


def _edt_py(sites: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Distance (cells) from every cell of ``sites`` (shape (W, H), C order) to the nearest
    ``True`` cell; at least one cell must be ``True``. Exact: the root of an integer."""
    width, height = sites.shape
    far = width + height  # beyond any real distance: far² > (W-1)² + (H-1)²
    # Pass 1: g[x, y] = distance along x to the nearest site of row y, swept over x in both
    # directions a whole row of y at a time (contiguous in memory).
    g = np.empty((width, height), dtype=np.int64)
    for y in range(height):
        g[0, y] = 0 if sites[0, y] else far
    for x in range(1, width):
        for y in range(height):
            g[x, y] = 0 if sites[x, y] else g[x - 1, y] + 1
    for x in range(width - 2, -1, -1):
        for y in range(height):
            if g[x + 1, y] < g[x, y]:
                g[x, y] = g[x + 1, y] + 1
    # Pass 2: along each line of fixed x, the lower envelope of (y - i)² + g[x, i]².
    out = np.empty((width, height), dtype=np.float64)
    s = np.zeros(height, dtype=np.int64)  # the envelope's parabolas (their apex y)...
    t = np.zeros(height, dtype=np.int64)  # ... and where each starts to be the lowest
    f = np.empty(height, dtype=np.int64)  # g[x, i]², for this line
    for x in range(width):
        for i in range(height):
            f[i] = g[x, i] * g[x, i]
        q = 0
        s[0] = 0
        t[0] = 0
        for u in range(1, height):
            while q >= 0:
                i = s[q]
                if (t[q] - i) * (t[q] - i) + f[i] <= (t[q] - u) * (t[q] - u) + f[u]:
                    break
                q -= 1
            if q < 0:
                q = 0
                s[0] = u
            else:
                i = s[q]
                w = 1 + (u * u - i * i + f[u] - f[i]) // (2 * (u - i))
                if w < height:
                    q += 1
                    s[q] = u
                    t[q] = w
        for u in range(height - 1, -1, -1):
            i = s[q]
            out[x, u] = np.sqrt(np.float64((u - i) * (u - i) + f[i]))
            if u == t[q]:
                q -= 1
    return out


_kernel: Callable[[NDArray[np.bool_]], NDArray[np.float64]] | None = None


def _compiled() -> Callable[[NDArray[np.bool_]], NDArray[np.float64]]:
    global _kernel
    if _kernel is None:
        import numba

        # cache=True: the machine code is kept beside this file, so a new process loads it
        # instead of compiling again (about 1.2 s the first time).
        _kernel = numba.njit(cache=True, nogil=True)(_edt_py)
    return _kernel


def warm_up() -> None:
    """Load (or compile) the compiled EDT now, so that the first step that needs it does not
    pay for it: a node calls this before its mission starts."""
    if ENABLED:
        _compiled()(np.ones((2, 2), dtype=np.bool_))


def edt(sites: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Seed 001 eq. 10, compiled: ``D(x) = min_s ||x - s||`` over the ``True`` cells of
    ``sites`` (shape (W, H), at least one ``True``), in cells; equal to SciPy's EDT. Without
    numba, the same algorithm runs in Python (slowly: for tests)."""
    kernel = _compiled() if AVAILABLE else _edt_py
    return kernel(np.ascontiguousarray(sites, dtype=np.bool_))


def _nearest_maximum_py(
    merit: NDArray[np.float64], px: NDArray[np.int64], py: NDArray[np.int64]
) -> tuple[int, int, int]:
    """``(x, y, k)``: among the cells where ``merit`` (shape (W, H)) is largest, each
    vehicle's nearest (squared Euclidean; ties: the first in row-major order over ``[x,
    y]``), then the vehicle ``k`` (of ``px``, ``py``: cells, 0-based) fewest Chebyshev steps
    from its own (ties: the first). ``maps.maxima`` + ``planners._nearest_vehicle`` in one."""
    width, height = merit.shape
    top = merit[0, 0]
    for x in range(width):
        for y in range(height):
            if merit[x, y] > top:
                top = merit[x, y]
    m = px.shape[0]
    best = np.full(m, np.iinfo(np.int64).max, dtype=np.int64)
    bx = np.zeros(m, dtype=np.int64)
    by = np.zeros(m, dtype=np.int64)
    for x in range(width):
        for y in range(height):
            if merit[x, y] == top:
                for k in range(m):
                    d = (x - px[k]) * (x - px[k]) + (y - py[k]) * (y - py[k])
                    if d < best[k]:
                        best[k] = d
                        bx[k] = x
                        by[k] = y
    j = 0
    steps = max(abs(bx[0] - px[0]), abs(by[0] - py[0]))
    for k in range(1, m):
        c = max(abs(bx[k] - px[k]), abs(by[k] - py[k]))
        if c < steps:
            j, steps = k, c
    return int(bx[j]), int(by[j]), j


_nearest_kernel: Callable[..., tuple[int, int, int]] | None = None


def _compiled_nearest() -> Callable[..., tuple[int, int, int]]:
    global _nearest_kernel
    if _nearest_kernel is None:
        import numba

        _nearest_kernel = numba.njit(cache=True, nogil=True)(_nearest_maximum_py)
    return _nearest_kernel


def use_for_small_grids() -> None:
    """Use :func:`nearest_maximum` compiled on small grids from now on, in this process (it
    loads numba: about 0.7 s once, repaid over many missions); idempotent."""
    global SMALL_GRIDS
    if ENABLED and not SMALL_GRIDS:
        one = np.zeros(1, dtype=np.int64)
        _compiled_nearest()(np.zeros((1, 1)), one, one)
        SMALL_GRIDS = True


def nearest_maximum_wanted(cells: int) -> bool:
    """Whether a merit grid of ``cells`` cells takes :func:`nearest_maximum`."""
    return ENABLED and SMALL_GRIDS and cells < CHOICE_MAX_CELLS


def nearest_maximum(merit: NDArray[np.float64], px: NDArray[np.int64], py: NDArray[np.int64]) -> tuple[int, int, int]:
    """:func:`_nearest_maximum_py`, compiled (in Python without numba: for tests)."""
    kernel = _compiled_nearest() if AVAILABLE else _nearest_maximum_py
    return kernel(np.ascontiguousarray(merit, dtype=np.float64), px, py)
