"""Seed 001 eq. 1: one cell per step, turns within ±135°, never off the grid."""

from hypothesis import given
from hypothesis import strategies as st

from uav_coop.search.kinematics import (
    HEADING_VECTORS,
    admissible_moves,
    quantize_heading,
    saturate_turn,
    step,
    straight_path,
    turn_between,
)

grids = st.tuples(st.integers(2, 12), st.integers(2, 12))


@st.composite
def states(draw):
    w, h = draw(grids)
    cell = (draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1)))
    return w, h, cell, draw(st.integers(0, 7))


@given(states(), st.lists(st.integers(0, 7), min_size=1, max_size=60))
def test_random_commands_never_leave_grid_or_turn_more_than_135(state, commands):
    w, h, cell, heading = state
    for wanted in commands:
        nxt, new_heading = step(cell, heading, wanted, w, h)
        assert 0 <= nxt[0] < w and 0 <= nxt[1] < h
        assert abs(turn_between(heading, new_heading)) <= 3  # never a reversal
        assert (nxt[0] - cell[0], nxt[1] - cell[1]) == HEADING_VECTORS[new_heading]  # one cell
        cell, heading = nxt, new_heading


@given(states(), st.integers(0, 7))
def test_boundary_rule_picks_admissible_move_closest_to_wanted(state, wanted):
    w, h, cell, heading = state
    nxt, new_heading = step(cell, heading, wanted, w, h)
    moves = admissible_moves(cell, heading, w, h)
    assert (nxt, new_heading) in moves
    best = min(abs(turn_between(wanted, hh)) for _, hh in moves)
    saturated = (heading + saturate_turn(turn_between(heading, wanted))) % 8
    dx, dy = HEADING_VECTORS[saturated]
    if 0 <= cell[0] + dx < w and 0 <= cell[1] + dy < h:
        assert new_heading == saturated  # inside the grid: the plain saturated turn
    else:
        assert abs(turn_between(wanted, new_heading)) == best


def test_reversal_is_saturated_to_a_left_135_turn():
    assert step((5, 5), 0, 4, 10, 10) == ((4, 6), 3)  # east, wants west: turns to 135°


def test_quantization_rounds_the_bearing_to_45_degrees():
    assert quantize_heading(10, 1) == 0
    assert quantize_heading(10, 5) == 1  # 26.6° is nearer 45° than 0°
    assert quantize_heading(-3, -3) == 5
    assert quantize_heading(0, -7) == 6
    assert quantize_heading(2, -5) == 6  # -68.2° rounds to -90°


def reference_path(cell, heading, goal, w, h):
    """The control law applied step by step, no caching."""
    path = []
    while cell != goal:
        cell, heading = step(cell, heading, quantize_heading(goal[0] - cell[0], goal[1] - cell[1]), w, h)
        path.append((cell, heading))
        assert len(path) < 4 * (w + h)
    return path


@given(states(), st.integers(0, 11), st.integers(0, 11))
def test_straight_path_equals_the_control_law_applied_step_by_step(state, gx, gy):
    w, h, cell, heading = state
    goal = (gx % w, gy % h)
    path = straight_path(cell, heading, goal, w, h)
    assert path == reference_path(cell, heading, goal, w, h)
    if cell != goal:
        assert path[-1][0] == goal
