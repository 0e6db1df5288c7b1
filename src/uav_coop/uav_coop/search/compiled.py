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

The ``horizon`` planner's kernels (:func:`best_path`, :func:`steps_to`, :func:`steps_near`, :func:`goal_kernels`,
:func:`choice_kernels`, :func:`hemmed_kernel`) run on every grid once a process builds that
planner (:func:`warm_up_horizon`, before its first step): at 50 × 50 its step is a few dozen
small array operations per vehicle, which NumPy's per-call cost would otherwise dominate. Each
does in loops the same IEEE operations, in the same order, as the NumPy path beside it (the
look-ahead's sums run term by term in both, not through BLAS, whose kernels differ between
machines), so plans are the same with or without numba (``tests/core/test_compiled.py``).

``UAV_COOP_COMPILED=0`` in the environment selects the SciPy path everywhere (as does a
machine without numba); the choice is read once, at import.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from typing import Any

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


_JITTED: dict[Callable[..., Any], Callable[..., Any]] = {}


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    """``function`` compiled by numba, once per process. cache=True keeps the machine code
    beside this file, so a new process loads it instead of compiling again (about a second per
    kernel the first time on a machine)."""
    kernel = _JITTED.get(function)
    if kernel is None:
        import numba

        kernel = _JITTED[function] = numba.njit(cache=True, nogil=True)(function)
    return kernel


def _compiled() -> Callable[[NDArray[np.bool_]], NDArray[np.float64]]:
    return _jit(_edt_py)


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


def _compiled_nearest() -> Callable[..., tuple[int, int, int]]:
    return _jit(_nearest_maximum_py)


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


def _steps_to_py(
    width: int, height: int, targets: NDArray[np.int64], limit: int, vx: NDArray[np.int64], vy: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Fewest steps from every state to any of ``targets`` (flat state indices ``(h * W + x) * H
    + y``) under the turn limit on the grid (seed 001 eq. 1): a breadth-first search backwards
    from the targets, up to ``limit`` steps (``inf`` beyond). ``vx``/``vy``: the heading unit
    vectors. The same numbers as SciPy's unweighted ``dijkstra`` on the reversed state graph."""
    n = 8 * width * height
    steps = np.full(n, np.inf)
    queue = np.empty(n, dtype=np.int64)
    head = 0
    tail = 0
    for t in targets:
        if steps[t] != 0.0:
            steps[t] = 0.0
            queue[tail] = t
            tail += 1
    while head < tail:
        state = queue[head]
        head += 1
        d = steps[state]
        if d >= limit:
            continue
        h2 = state // (width * height)
        rest = state - h2 * width * height
        x2 = rest // height
        y2 = rest - x2 * height
        # Predecessors: one step with heading h2 led here from (x2, y2) - e(h2), with any
        # heading but the reverse of h2 (the turn limit, ±135°).
        x = x2 - vx[h2]
        y = y2 - vy[h2]
        if x < 0 or x >= width or y < 0 or y >= height:
            continue
        for h in range(8):
            if h == (h2 + 4) % 8:
                continue
            prev = (h * width + x) * height + y
            if steps[prev] == np.inf:
                steps[prev] = d + 1.0
                queue[tail] = prev
                tail += 1
    return steps


_HEADING_X = np.array([1, 1, 0, -1, -1, -1, 0, 1], dtype=np.int64)
_HEADING_Y = np.array([0, 1, 1, 1, 0, -1, -1, -1], dtype=np.int64)


def steps_to(width: int, height: int, targets: list[int], limit: float) -> NDArray[np.float64] | None:
    """:func:`_steps_to_py` compiled; ``None`` without numba (callers then use SciPy's search,
    which finds the same numbers)."""
    if not ENABLED:
        return None
    bound = int(min(limit, 8 * width * height))
    kernel = _jit(_steps_to_py)
    return kernel(width, height, np.asarray(targets, dtype=np.int64), bound, _HEADING_X, _HEADING_Y)  # type: ignore[no-any-return]


def _best_path_py(
    cells: NDArray[np.int64],
    fresh: NDArray[np.bool_],
    value: NDArray[np.float64],
    weights: NDArray[np.float64],
    end_steps: NDArray[np.float64],
    ends: NDArray[np.int64],
    goal_cell: int,
    progress: float,
    start_steps: float,
) -> int:
    """The ``horizon`` look-ahead's choice (:mod:`uav_coop.search.horizon`, step 3): the first
    path ``p`` of the largest ``Σ_t w_t value[c_pt] [fresh_pt] + progress (start_steps -
    end_steps[ends_p])``, a path through ``goal_cell`` counting 0 steps to go. The sum runs
    over ``t`` in order, as :func:`best_path`'s NumPy path adds it, so both agree bit for bit."""
    n_paths, horizon = cells.shape
    best = -np.inf
    choice = 0
    for p in range(n_paths):
        gain = 0.0
        through = False
        for t in range(horizon):
            c = cells[p, t]
            gain = gain + (value[c] * (1.0 if fresh[p, t] else 0.0)) * weights[t]
            if c == goal_cell:
                through = True
        to_go = 0.0 if through else end_steps[ends[p]]
        score = gain + progress * (start_steps - to_go)
        if score > best or p == 0:
            best = score
            choice = p
    return choice


def best_path(
    cells: NDArray[np.int64],
    fresh: NDArray[np.bool_],
    value: NDArray[np.float64],
    weights: NDArray[np.float64],
    end_steps: NDArray[np.float64],
    ends: NDArray[np.int64],
    goal_cell: int,
    progress: float,
    start_steps: float,
) -> int:
    """:func:`_best_path_py`, compiled; without numba the same sums in NumPy, term by term."""
    if ENABLED:
        return int(_jit(_best_path_py)(cells, fresh, value, weights, end_steps, ends, goal_cell, progress, start_steps))
    gain = np.zeros(cells.shape[0])
    for t in range(cells.shape[1]):
        gain = gain + (value[cells[:, t]] * fresh[:, t]) * weights[t]
    to_go = end_steps[ends]
    to_go[(cells == goal_cell).any(axis=1)] = 0.0
    return int(np.argmax(gain + progress * (start_steps - to_go)))


def _reach_and_edge_py(
    xs: NDArray[np.int64], ys: NDArray[np.int64], gx: int, gy: int, width: int, height: int, margin: int
) -> tuple[int, bool]:
    """``(reach, near_edge)`` of states ``xs``, ``ys`` for a goal ``(gx, gy)``: the largest
    Chebyshev distance to the goal, and whether the goal or a state is within ``margin`` of
    an edge (the ``horizon`` planner's choice of an exact or a tabled time to go)."""
    reach = 0
    near = min(gx, gy, width - 1 - gx, height - 1 - gy) < margin
    for k in range(xs.shape[0]):
        d = max(abs(xs[k] - gx), abs(ys[k] - gy))
        if d > reach:
            reach = d
        if xs[k] < margin or ys[k] < margin or xs[k] >= width - margin or ys[k] >= height - margin:
            near = True
    return reach, near


def _tabled_steps_py(
    xs: NDArray[np.int64],
    ys: NDArray[np.int64],
    heads: NDArray[np.int64],
    gx: int,
    gy: int,
    cost: NDArray[np.int64],
    radius: int,
) -> NDArray[np.float64]:
    """Steps to the goal ``(gx, gy)`` from each state: ``cost[h, R + ox, R + oy]`` within the
    table's radius, the Chebyshev distance beyond (the ``horizon`` planner away from edges)."""
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        ox = xs[k] - gx
        oy = ys[k] - gy
        if abs(ox) <= radius and abs(oy) <= radius:
            out[k] = cost[heads[k], ox + radius, oy + radius]
        else:
            out[k] = max(abs(ox), abs(oy))
    return out


def goal_kernels() -> tuple[Callable[..., tuple[int, bool]], Callable[..., NDArray[np.float64]]] | None:
    """:func:`_reach_and_edge_py` and :func:`_tabled_steps_py` compiled, ``None`` without numba
    (the planner then computes the same integers in NumPy)."""
    return (_jit(_reach_and_edge_py), _jit(_tabled_steps_py)) if ENABLED else None


def _best_values_py(post: NDArray[np.float64], discount: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_x post[i, x] discount[x]`` for each ``i`` (the ``horizon`` planner's ``b_iv``)."""
    n, width, height = post.shape
    out = np.empty(n)
    for i in range(n):
        top = post[i, 0, 0] * discount[0, 0]
        for x in range(width):
            for y in range(height):
                v = post[i, x, y] * discount[x, y]
                if v > top:
                    top = v
        out[i] = top
    return out


def _goal_py(
    target: NDArray[np.float64],
    total: NDArray[np.float64],
    taken: NDArray[np.bool_],
    discount: NDArray[np.float64],
    others: float,
) -> int:
    """The flat index (row-major over ``[x, y]``, first on ties) of the largest ``q(x)
    discount[x]`` with ``q = target + others (total - target)``, 0 where ``taken``: the
    ``horizon`` planner's goal ``x*``, the arithmetic of its NumPy path term by term."""
    width, height = target.shape
    best = -np.inf
    choice = 0
    for x in range(width):
        for y in range(height):
            q = 0.0 if taken[x, y] else target[x, y] + others * (total[x, y] - target[x, y])
            v = q * discount[x, y]
            if v > best or (x == 0 and y == 0):
                best = v
                choice = x * height + y
    return choice


def choice_kernels() -> tuple[Callable[..., NDArray[np.float64]], Callable[..., int]] | None:
    """:func:`_best_values_py` and :func:`_goal_py` compiled, ``None`` without numba."""
    return (_jit(_best_values_py), _jit(_goal_py)) if ENABLED else None


def _hemmed_py(sensed: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Share of each cell's 8 neighbours that are ``sensed`` or off the grid (the ``horizon``
    planner's ``h``): a count of eight, divided by 8, exact either way."""
    width, height = sensed.shape
    out = np.empty((width, height))
    for x in range(width):
        for y in range(height):
            count = 0
            for dx in range(-1, 2):
                for dy in range(-1, 2):
                    if dx == 0 and dy == 0:
                        continue
                    nx = x + dx
                    ny = y + dy
                    if nx < 0 or ny < 0 or nx >= width or ny >= height or sensed[nx, ny]:
                        count += 1
            out[x, y] = count / 8.0
    return out


def hemmed_kernel() -> Callable[[NDArray[np.bool_]], NDArray[np.float64]] | None:
    """:func:`_hemmed_py` compiled, ``None`` without numba."""
    return _jit(_hemmed_py) if ENABLED else None


def warm_up_horizon() -> None:
    """Load (or compile) the ``horizon`` planner's kernels now: a planner calls this as it is
    built, so that no step's deadline pays for it (compiling them takes seconds the first time
    on a machine; afterwards numba's cache loads them in milliseconds). numba compiles one
    version per argument type (layout, read-only or not), so these calls pass the types the
    planner passes."""
    if not ENABLED:
        return

    def frozen(a: NDArray[Any]) -> NDArray[Any]:
        a.setflags(write=False)
        return a

    ints = np.zeros(1, dtype=np.int64)
    steps_to(2, 2, [0], 1)
    steps_near(2, 2, (0, 0), 1)
    cells = frozen(np.zeros((1, 1), dtype=np.int64))
    best_path(
        cells, np.ones((1, 1), dtype=np.bool_), np.zeros(1), np.ones(1), np.zeros(8), frozen(ints.copy()), -1, 0.5, 0.0
    )
    kernels = goal_kernels()
    assert kernels is not None
    kernels[0](ints, ints, 0, 0, 2, 2, 1)
    kernels[1](ints, ints, frozen(ints.copy()), 0, 0, frozen(np.zeros((8, 1, 1), dtype=np.int64)), 0)
    choice = choice_kernels()
    assert choice is not None
    grid = np.zeros((2, 2))
    strided = np.zeros((1, 4, 4))[0, 1:3, 1:3]  # a vehicle's discount: a view of a larger table
    choice[0](np.zeros((1, 2, 2)), strided)
    choice[1](np.zeros((1, 2, 2))[0], grid, np.zeros((2, 2), dtype=np.bool_), strided, 0.1)
    hemmed = hemmed_kernel()
    assert hemmed is not None
    hemmed(np.zeros((2, 2), dtype=np.bool_))


def _steps_near_py(
    width: int, height: int, gx: int, gy: int, limit: int, vx: NDArray[np.int64], vy: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Fewest steps to the cell ``(gx, gy)`` (any heading) from every state of the box of
    Chebyshev radius ``limit`` around it, clipped to the grid, shape ``(8, bw, bh)`` from the
    box's low corner; ``inf`` beyond ``limit`` steps. Exact: a flight of ``d <= limit`` steps
    to the goal never leaves that box (each step changes the Chebyshev distance by one at most),
    so the search backwards needs no state outside it."""
    x0 = max(gx - limit, 0)
    y0 = max(gy - limit, 0)
    bw = min(gx + limit + 1, width) - x0
    bh = min(gy + limit + 1, height) - y0
    steps = np.full((8, bw, bh), np.inf)
    queue = np.empty(8 * bw * bh, dtype=np.int64)
    tail = 0
    for h in range(8):
        steps[h, gx - x0, gy - y0] = 0.0
        queue[tail] = (h * bw + gx - x0) * bh + gy - y0
        tail += 1
    head = 0
    while head < tail:
        state = queue[head]
        head += 1
        h2 = state // (bw * bh)
        rest = state - h2 * bw * bh
        x2 = rest // bh
        y2 = rest - x2 * bh
        d = steps[h2, x2, y2]
        if d >= limit:
            continue
        x = x2 - vx[h2]
        y = y2 - vy[h2]
        if x < 0 or x >= bw or y < 0 or y >= bh:
            continue
        for h in range(8):
            if h == (h2 + 4) % 8:
                continue
            if steps[h, x, y] == np.inf:
                steps[h, x, y] = d + 1.0
                queue[tail] = (h * bw + x) * bh + y
                tail += 1
    return steps


def steps_near(width: int, height: int, goal: tuple[int, int], limit: int) -> NDArray[np.float64] | None:
    """:func:`_steps_near_py` compiled; ``None`` without numba (callers search the whole state
    graph with SciPy and cut the same box out of it)."""
    if not ENABLED:
        return None
    return _jit(_steps_near_py)(width, height, goal[0], goal[1], limit, _HEADING_X, _HEADING_Y)  # type: ignore[no-any-return]
