"""Waypoints sampled by importance on a Voronoi partition, and the cheapest path through them."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.risk import HostileArea, hazard_grid
from uav_coop.planning.roadmap import RoadmapConfig, build_roadmap, importance, polyline_cost, sample_waypoints


def test_on_flat_ground_the_path_is_nearly_straight():
    roadmap = build_roadmap(np.zeros((40, 40)), [(2.0, 3.0), (37.0, 30.0)], RoadmapConfig(samples=400))
    path = roadmap.path((2.0, 3.0), (37.0, 30.0))
    assert path.risk == 0.0
    assert path.length <= 1.1 * math.dist((2.0, 3.0), (37.0, 30.0))
    assert path.cost == pytest.approx(0.05 * path.length)


def test_waypoints_crowd_where_the_hazard_changes_fastest():
    hazard = hazard_grid(60, 60, [HostileArea((30.0, 30.0), 1.0, 6.0)])
    points = sample_waypoints(hazard, np.empty((0, 2)), RoadmapConfig(samples=2000), np.random.default_rng(1))
    d = np.hypot(points[:, 0] - 30.0, points[:, 1] - 30.0)
    rim = np.mean((d > 2.0) & (d < 8.0))  # where |∇h| is large
    rim_area = math.pi * (8.0**2 - 2.0**2) / 60**2
    assert rim > 3 * rim_area
    weight = importance(hazard, 0.25)
    assert weight.min() > 0 and weight[30, 30] < weight[34, 30]  # the centre is flat, the rim is steep


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_the_path_goes_round_a_threat_on_the_straight_line_and_its_cost_adds_up(seed):
    rng = np.random.default_rng(seed)
    start, goal = (2.0, float(rng.uniform(5, 35))), (37.0, float(rng.uniform(5, 35)))
    middle = ((start[0] + goal[0]) / 2, (start[1] + goal[1]) / 2)
    hazard = hazard_grid(40, 40, [HostileArea(middle, 1.0, 4.0)])
    config = RoadmapConfig(samples=300)
    roadmap = build_roadmap(hazard, [start, goal], config, np.random.default_rng(seed))
    path = roadmap.path(start, goal)
    assert tuple(path.points[0]) == start and tuple(path.points[-1]) == goal
    edges = {tuple(e) for e in roadmap.edges.tolist()}
    idx = [roadmap.index(tuple(p)) for p in path.points]
    assert all((min(a, b), max(a, b)) in edges for a, b in itertools.pairwise(idx))
    assert path.cost == pytest.approx(path.risk + config.length_weight * path.length)
    assert (path.risk, path.length) == pytest.approx(polyline_cost(hazard, path.points, config))
    straight_risk, straight_length = polyline_cost(hazard, np.array([start, goal]), config)
    assert path.cost <= straight_risk + config.length_weight * straight_length
    assert path.risk < 0.3 * straight_risk


def test_the_risk_integral_is_exact_on_uniform_hazard_and_the_roadmap_is_seeded():
    config = RoadmapConfig(samples=50)
    risk, length = polyline_cost(np.full((10, 10), 0.2), np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 9.0]]), config)
    assert (risk, length) == pytest.approx((0.2 * 10.0, 10.0))
    hazard = hazard_grid(30, 30, [HostileArea((15.0, 15.0), 0.5, 5.0)])
    a = build_roadmap(hazard, [(0.0, 0.0)], config, np.random.default_rng(4))
    b = build_roadmap(hazard, [(0.0, 0.0)], config, np.random.default_rng(4))
    assert np.array_equal(a.points, b.points) and np.array_equal(a.edges, b.edges)
    with pytest.raises(ValueError, match="is not a waypoint"):
        a.path((0.0, 0.0), (3.3, 3.3))
    with pytest.raises(ValueError, match="samples must be >= 0"):
        RoadmapConfig(samples=-1)
