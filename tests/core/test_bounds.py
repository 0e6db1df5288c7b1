"""Oracle makespan and coverage bound: exact, and below every planner."""

import itertools
import math
from collections import deque

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop.scenario import load_scenario
from uav_coop.search import bounds
from uav_coop.search.kinematics import admissible_moves
from uav_coop.sim.runner import run_mission
from uav_coop.studies import montecarlo as mc


def bfs_times(start, w, h):
    """Plain BFS over (cell, heading): the reference for the scipy search."""
    dist = {start: 0}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        for nxt in admissible_moves(state[0], state[1], w, h):
            if nxt not in dist:
                dist[nxt] = dist[state] + 1
                queue.append(nxt)
    return dist


def reference_oracle(starts, targets, w, h):
    from functools import cache

    @cache
    def times(state):
        return bfs_times(state, w, h)

    def route(start, order):
        frontier = {start: 0}
        for t in order:  # exact: keep every arrival heading
            nxt = {}
            for state, t0 in frontier.items():
                for (cell, heading), d in times(state).items():
                    if cell == t and t0 + d < nxt.get((cell, heading), math.inf):
                        nxt[(cell, heading)] = t0 + d
            frontier = nxt
        return min(frontier.values())

    best = math.inf
    for assignment in itertools.product(range(len(starts)), repeat=len(targets)):
        span = 0
        for v in set(assignment):
            mine = [t for t, a in zip(targets, assignment, strict=True) if a == v]
            span = max(span, min(route(starts[v], order) for order in itertools.permutations(mine)))
        best = min(best, span)
    return best


@st.composite
def small_problem(draw):
    w, h = draw(st.integers(3, 8)), draw(st.integers(3, 8))
    cell = st.tuples(st.integers(0, w - 1), st.integers(0, h - 1))
    starts = draw(st.lists(st.tuples(cell, st.integers(0, 7)), min_size=1, max_size=3))
    targets = draw(st.lists(cell, min_size=1, max_size=3, unique=True))
    return w, h, starts, targets


@given(small_problem())
def test_oracle_makespan_equals_exhaustive_reference(problem):
    w, h, starts, targets = problem
    bounds._start_times.cache_clear()
    assert bounds.oracle_makespan(starts, targets, w, h) == reference_oracle(starts, targets, w, h)


def test_travel_times_match_plain_bfs():
    ref = bfs_times(((2, 3), 5), 7, 6)
    got = bounds.travel_times([((2, 3), 5)], 7, 6)[0]
    for (cell, heading), d in ref.items():
        assert got[heading, cell[0], cell[1]] == d
    assert np.isfinite(got).sum() == len(ref)


def test_coverage_bound_of_point_targets_is_the_latest_reach_time():
    starts = [((0, 0), 0)]
    reach = bounds.reach_times(starts, 20, 20)
    cells = [(5, 9), (12, 3)]
    dists = []
    for c in cells:
        p = np.zeros((20, 20))
        p[c] = 1.0
        dists.append(p)
    assert bounds.coverage_bound(starts, dists, 100, 20, 20) == max(reach[c] for c in cells)
    assert bounds.coverage_bound(starts, dists, 5, 20, 20) == 5  # capped at k_max


def test_coverage_bound_counts_the_cells_a_team_can_sense():
    # One vehicle, a target uniform over 40 cells all within reach at once: after t steps
    # at most t + 1 of them are sensed, so P(T > t) >= 1 - (t+1)/40.
    starts = [((0, 0), 1)]
    p = np.zeros((10, 10))
    p[:4, :] = 1 / 40
    got = bounds.coverage_bound(starts, [p], 200, 10, 10)
    relaxed = sum(max(0.0, 1 - (t + 1) / 40) for t in range(200))
    assert got >= relaxed - 1e-9


@pytest.mark.parametrize("level", [0.5, 1.5, 3.0])
def test_every_planner_takes_at_least_the_oracle_makespan(level):
    base = load_scenario("default")
    config = mc.MonteCarloConfig(seed=7)
    for index in range(3):
        s = mc.configuration_scenario(base, config, index, level)
        for planner in ("es", "ppp", "mppp"):
            r = run_mission(s, planner)
            oracle = r.bounds["oracle_makespan"]
            assert oracle is not None
            assert r.steps >= min(oracle, r.k_max)
            for t in r.targets:  # and each target no earlier than its own reach time
                if t["found_step"] is not None:
                    reach = bounds.reach_times([(v.start, v.heading) for v in s.public.vehicles], 50, 50)
                    assert t["found_step"] >= reach[t["cell"][0] - 1, t["cell"][1] - 1]


def test_ring_distribution_matches_the_monte_carlo_placement():
    p = bounds.ring_distribution((10, 10), 6.0, 50, 50)
    assert p.sum() == pytest.approx(1.0)
    xs, ys = np.nonzero(p)
    radii = np.hypot(xs - 10, ys - 10)
    assert np.all(np.abs(radii - 6.0) <= math.sqrt(2) / 2 + 1e-9)
