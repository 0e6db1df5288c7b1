"""Reference paths smoothed into Dubins-feasible curves (seed 000 §4)."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.dubins import Pose, max_turn_rate
from uav_coop.planning.pareto import TransitProblem, pareto_paths
from uav_coop.planning.risk import HostileArea, hazard_grid
from uav_coop.planning.smoothing import SmoothingConfig, simplify, smooth_path


def _segment_distance(p, a, b):
    ax, ay = a
    bx, by = b
    length2 = (bx - ax) ** 2 + (by - ay) ** 2
    f = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p[0] - ax) * (bx - ax) + (p[1] - ay) * (by - ay)) / length2))
    return math.dist(p, (ax + f * (bx - ax), ay + f * (by - ay)))


@given(st.lists(st.tuples(st.integers(0, 30), st.integers(0, 30)), min_size=1, max_size=40), st.floats(0.1, 3.0))
def test_simplify_keeps_the_ends_and_every_dropped_point_within_the_tolerance(points, tolerance):
    kept = simplify(points, tolerance)
    assert kept[0] == 0 and kept[-1] == len(points) - 1 and kept == sorted(set(kept))
    for a, b in itertools.pairwise(kept):
        for k in range(a + 1, b):
            if points[a] != points[b]:
                # within the tolerance of the line through the kept neighbours (RDP's test)
                (ax, ay), (bx, by), (px, py) = points[a], points[b], points[k]
                d = abs((bx - ax) * (ay - py) - (ax - px) * (by - ay)) / math.dist(points[a], points[b])
                assert d <= tolerance + 1e-9


def random_plan(seed):
    rng = np.random.default_rng(seed)
    areas = [
        HostileArea((float(x), float(y)), 0.3, float(r)) for x, y, r in rng.uniform((5, 5, 2), (35, 35, 6), (4, 3))
    ]
    start = tuple(int(v) for v in rng.integers(0, 40, 2))
    goal = tuple(int(v) for v in rng.integers(0, 40, 2))
    problem = TransitProblem(hazard_grid(40, 40, areas), (start,), (goal,))
    return pareto_paths(problem, (1.0,)).paths[0]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.floats(-math.pi, math.pi), st.floats(0.5, 3.0))
def test_a_smoothed_plan_is_dubins_feasible_from_the_pose_to_the_goal(seed, heading, radius):
    path = random_plan(seed)
    start = Pose(path[0][0] + 0.3, path[0][1] - 0.2, heading)
    config = SmoothingConfig(radius=radius)
    curve = smooth_path(path, start, config)
    assert curve[0] == start
    if len(path) > 1 and math.dist((start.x, start.y), path[-1]) > 0:
        assert math.dist((curve[-1].x, curve[-1].y), path[-1]) < 1e-6
    assert max_turn_rate(curve) <= (1 / radius) * (1 + 1e-6)
    steps = [math.hypot(q.x - p.x, q.y - p.y) for p, q in itertools.pairwise(curve)]
    assert all(s <= config.spacing + 1e-9 for s in steps)


def test_a_straight_path_stays_straight_and_a_corner_is_rounded_within_the_radius():
    config = SmoothingConfig(radius=1.5)
    straight = smooth_path([(0, 0), (1, 0), (2, 0), (9, 0)], Pose(0.0, 0.0, 0.0), config)
    assert all(abs(p.y) < 1e-12 and p.theta == 0.0 for p in straight)
    corner = [(x, 0) for x in range(11)] + [(10, y) for y in range(1, 11)]
    curve = smooth_path(corner, Pose(0.0, 0.0, 0.0), config)
    assert max_turn_rate(curve) <= (1 / 1.5) * (1 + 1e-6)
    polyline = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    worst = max(min(_segment_distance((p.x, p.y), a, b) for a, b in itertools.pairwise(polyline)) for p in curve)
    assert 0.1 < worst <= 1.5  # it cuts the corner, by less than a turn radius
    assert smooth_path([(4, 4)], Pose(4.0, 4.0, 1.0), config) == [Pose(4.0, 4.0, 1.0)]
    with pytest.raises(ValueError, match="radius must be a positive finite number"):
        SmoothingConfig(radius=0.0)
