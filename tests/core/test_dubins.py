"""Dubins paths: known lengths, every word ends at the goal, invariances, the turn limit."""

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.dubins import WORDS, Pose, all_paths, max_turn_rate, mod2pi, shortest_path

coord = st.floats(-50, 50, allow_nan=False)
angle = st.floats(0, 2 * math.pi, allow_nan=False, exclude_max=True)
radius = st.floats(0.5, 10, allow_nan=False)


def close(p, q, tol=1e-6):
    return math.hypot(p.x - q.x, p.y - q.y) < tol and abs(math.remainder(p.theta - q.theta, 2 * math.pi)) < tol


@pytest.mark.parametrize(
    ("goal", "r", "length", "turns"),
    [
        (Pose(7.0, 0.0, 0.0), 1.0, 7.0, ""),  # straight ahead: no turning at all
        (Pose(0.0, 2.0, math.pi), 1.0, math.pi, "L"),  # a left half circle
        (Pose(0.0, -6.0, math.pi), 3.0, 3 * math.pi, "R"),  # a right half circle, radius 3
        (Pose(2.0, 2.0, math.pi / 2), 2.0, math.pi, "L"),  # a quarter circle of radius 2
        (Pose(2.0, 2.0, 0.0), 1.0, math.pi, "LR"),  # an S-bend: a quarter left, a quarter right
    ],
)
def test_known_lengths(goal, r, length, turns):
    path = shortest_path(Pose(0.0, 0.0, 0.0), goal, r)
    assert path.length == pytest.approx(length)
    used = "".join(k for k, seg in zip(path.word, path.segments, strict=True) if seg > 1e-9 and k != "S")
    assert used == turns
    assert close(path.at(path.length), goal)


def test_a_goal_too_close_behind_needs_a_loop_longer_than_a_circle():
    # one unit behind, facing the same way: no short cut exists
    path = shortest_path(Pose(0.0, 0.0, 0.0), Pose(-1.0, 0.0, 0.0), 1.0)
    assert path.length > 2 * math.pi - 1.0 and close(path.at(path.length), Pose(-1.0, 0.0, 0.0))


@settings(max_examples=300, deadline=None)
@given(coord, coord, angle, coord, coord, angle, radius)
def test_every_word_it_returns_ends_exactly_at_the_goal(x0, y0, t0, x1, y1, t1, r):
    start, goal = Pose(x0, y0, t0), Pose(x1, y1, t1)
    paths = all_paths(start, goal, r)
    assert paths, "a Dubins path always exists"
    assert {p.word for p in paths} <= set(WORDS)
    assert [p.length for p in paths] == sorted(p.length for p in paths)
    for path in paths:
        assert all(seg >= 0 for seg in path.segments)
        end = path.at(path.length)
        assert close(end, goal, tol=1e-6 * max(1.0, r, math.hypot(x1 - x0, y1 - y0))), path.word
    shortest = paths[0]
    d = math.hypot(x1 - x0, y1 - y0)
    assert d - 1e-9 <= shortest.length <= d + 2 * r + 4 * math.pi * r


@settings(max_examples=150, deadline=None)
@given(coord, coord, angle, radius, st.floats(0.1, 5), angle)
def test_length_is_invariant_to_moving_and_turning_the_frame_and_scales_with_it(x1, y1, t1, r, k, rot):
    start, goal = Pose(0.0, 0.0, 0.0), Pose(x1, y1, t1)
    base = shortest_path(start, goal, r).length
    c, s = math.cos(rot), math.sin(rot)

    def moved(p):
        return Pose(5 + c * p.x - s * p.y, -3 + s * p.x + c * p.y, mod2pi(p.theta + rot))

    assert shortest_path(moved(start), moved(goal), r).length == pytest.approx(base, rel=1e-6, abs=1e-6)
    scaled = shortest_path(Pose(0.0, 0.0, 0.0), Pose(k * x1, k * y1, t1), k * r).length
    assert scaled == pytest.approx(k * base, rel=1e-6, abs=1e-6)
    mirrored = shortest_path(Pose(0.0, 0.0, 0.0), Pose(x1, -y1, mod2pi(-t1)), r).length  # L <-> R
    assert mirrored == pytest.approx(base, rel=1e-6, abs=1e-6)


@settings(max_examples=100, deadline=None)
@given(coord, coord, angle, radius)
def test_sampled_paths_never_turn_tighter_than_the_radius(x1, y1, t1, r):
    path = shortest_path(Pose(0.0, 0.0, 0.0), Pose(x1, y1, t1), r)
    poses = path.sample(r / 10)
    assert close(poses[-1], Pose(x1, y1, t1), tol=1e-6 * max(1.0, r, math.hypot(x1, y1)))
    assert max_turn_rate(poses) <= (1 / r) * (1 + 1e-6)
    steps = [math.hypot(q.x - p.x, q.y - p.y) for p, q in itertools.pairwise(poses)]
    assert max(steps, default=0.0) <= r / 10 + 1e-9


def test_turn_rate_check_catches_a_corner_and_bad_arguments_are_refused():
    corner = [Pose(0.0, 0.0, 0.0), Pose(1.0, 0.0, 0.0), Pose(1.0, 1.0, math.pi / 2)]
    assert max_turn_rate(corner) > 1.0  # a right angle within a metre: tighter than radius 1
    with pytest.raises(ValueError, match="radius must be a positive finite number, got 0"):
        shortest_path(Pose(0, 0, 0), Pose(1, 1, 0), 0)
    with pytest.raises(ValueError, match="step must be positive"):
        shortest_path(Pose(0, 0, 0), Pose(1, 1, 0), 1.0).sample(0)
