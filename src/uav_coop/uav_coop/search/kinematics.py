"""Grid kinematics of seed 001 (eq. 1).

Cells are integer pairs ``(x, y)`` indexing a ``W x H`` grid with ``0 <= x < W`` and
``0 <= y < H`` (0-based; scenario files use the paper's 1-based coordinates and convert at
the boundary, see :mod:`uav_coop.scenario`). A heading is an integer ``h`` in ``0..7``
meaning the angle ``45° * h`` measured counter-clockwise from the +x axis, so ``h = 0``
is east and ``h = 2`` is north (+y).

One step moves exactly one cell (a diagonal step counts as one step ``d``, as in the
paper). The turn between consecutive headings is saturated to ±135° (seed 001, the
saturation function ``f_{e_i}`` after eq. 9), so seven of the eight neighbours are
reachable and reversal is not. A move that would leave the grid is replaced by the
admissible move (turn within ±135°, destination inside the grid) whose heading is closest
to the wanted heading (DESIGN.md §2).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Final

#: Unit cell offset of each heading 0..7 (45° apart, counter-clockwise from +x).
HEADING_VECTORS: Final[tuple[tuple[int, int], ...]] = (
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
)
N_HEADINGS: Final = 8
#: Largest turn per step, in units of 45° (±135°).
MAX_TURN: Final = 3

Cell = tuple[int, int]


def turn_between(current: int, wanted: int) -> int:
    """Signed turn from ``current`` to ``wanted`` heading, in 45° units in ``-4..3``.

    A reversal (180°) is reported as ``-4``; :func:`saturate_turn` decides its side.
    """
    return (wanted - current + 4) % N_HEADINGS - 4


def saturate_turn(turn: int) -> int:
    """Seed 001 saturation ``f_e``: clamp a turn (45° units) to ``[-3, 3]``.

    A reversal (``±4``) has no sign in the paper; we turn left (+135°), a documented,
    deterministic choice.
    """
    if abs(turn) >= N_HEADINGS // 2:
        return MAX_TURN
    return max(-MAX_TURN, min(MAX_TURN, turn))


def quantize_heading(dx: float, dy: float) -> int:
    """Seed 001 eq. 8: the bearing ``atan2(dy, dx)`` rounded to the nearest 45° heading.

    Integer offsets never fall exactly between two headings (tan 22.5° is irrational), so
    the rounding has no ties on the grid.
    """
    return round(math.atan2(dy, dx) / (math.pi / 4)) % N_HEADINGS


def inside(cell: Cell, width: int, height: int) -> bool:
    return 0 <= cell[0] < width and 0 <= cell[1] < height


def step(cell: Cell, heading: int, wanted: int, width: int, height: int) -> tuple[Cell, int]:
    """Advance one step toward heading ``wanted`` (seed 001 eq. 1 with saturation).

    Returns the new cell and heading. The turn is saturated to ±135°; if the saturated move
    leaves the grid it is replaced by the admissible in-grid move whose heading is closest
    to ``wanted`` (ties: the smaller turn from ``heading``, then the left turn). The grid
    must be at least 2x2, which guarantees an admissible move from every state.
    """
    new_heading = (heading + saturate_turn(turn_between(heading, wanted))) % N_HEADINGS
    dx, dy = HEADING_VECTORS[new_heading]
    nxt = (cell[0] + dx, cell[1] + dy)
    if inside(nxt, width, height):
        return nxt, new_heading
    best: tuple[int, int, int] | None = None
    best_heading = -1
    for turn in (0, 1, -1, 2, -2, 3, -3):
        h = (heading + turn) % N_HEADINGS
        dx, dy = HEADING_VECTORS[h]
        if not inside((cell[0] + dx, cell[1] + dy), width, height):
            continue
        key = (abs(turn_between(wanted, h)), abs(turn), -turn)
        if best is None or key < best:
            best, best_heading = key, h
    if best is None:  # pragma: no cover - impossible on a grid of at least 2x2
        raise ValueError(f"no admissible move from {cell} heading {heading} on {width}x{height}")
    dx, dy = HEADING_VECTORS[best_heading]
    return (cell[0] + dx, cell[1] + dy), best_heading


def admissible_moves(cell: Cell, heading: int, width: int, height: int) -> list[tuple[Cell, int]]:
    """Every state reachable in one step: turn within ±135° and destination in the grid."""
    moves = []
    for turn in range(-MAX_TURN, MAX_TURN + 1):
        h = (heading + turn) % N_HEADINGS
        dx, dy = HEADING_VECTORS[h]
        nxt = (cell[0] + dx, cell[1] + dy)
        if inside(nxt, width, height):
            moves.append((nxt, h))
    return moves


def straight_path(
    cell: Cell, heading: int, goal: Cell, width: int, height: int, max_len: int | None = None
) -> list[tuple[Cell, int]]:
    """The quantised straight path from ``(cell, heading)`` to ``goal`` (seed 001 eq. 8).

    Applies the control law toward the fixed point ``goal`` until the vehicle stands on it:
    each step heads along the quantised bearing to the goal, saturated. Returns the states
    after each step (the start state excluded); empty when ``cell == goal``. ``max_len``
    (default ``4 * (width + height)``) bounds the path; the law reaches any goal well
    before that on a grid, the bound only guards against a malformed call.

    Once a step needs no saturation the rest of the path depends only on the offset to the
    goal (each quantised step moves toward the goal in both coordinates, so the path stays
    in the box spanned by cell and goal and the boundary rule never applies): that part
    comes from a cache of relative paths, which makes planning cheap.
    """
    limit = 4 * (width + height) if max_len is None else max_len
    path: list[tuple[Cell, int]] = []
    while cell != goal and len(path) < limit:
        dx, dy = goal[0] - cell[0], goal[1] - cell[1]
        wanted = quantize_heading(dx, dy)
        if abs(turn_between(heading, wanted)) <= MAX_TURN:
            x, y = cell
            rest = [((x + ox, y + oy), h) for ox, oy, h in _relative_path(dx, dy)]
            path.extend(rest[: limit - len(path)])
            break
        cell, heading = step(cell, heading, wanted, width, height)
        path.append((cell, heading))
    return path


@lru_cache(maxsize=1 << 16)
def _relative_path(dx: int, dy: int) -> tuple[tuple[int, int, int], ...]:
    """Offsets and headings of the unsaturated quantised path from offset ``(dx, dy)`` to 0."""
    out = []
    ox = oy = 0
    heading = quantize_heading(dx, dy)
    while (ox, oy) != (dx, dy):
        wanted = quantize_heading(dx - ox, dy - oy)
        turn = turn_between(heading, wanted)
        if abs(turn) > MAX_TURN:  # pragma: no cover - a quantised approach never reverses
            raise AssertionError(f"quantised path from offset {(dx, dy)} needs a reversal")
        heading = wanted
        sx, sy = HEADING_VECTORS[heading]
        ox, oy = ox + sx, oy + sy
        out.append((ox, oy, heading))
    return tuple(out)
