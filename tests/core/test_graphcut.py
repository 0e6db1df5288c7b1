"""Graph-cut minimal-risk paths: the cut's cost equals the exact search's, always."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.graphcut import QUANTUM, CornerLattice, cut_path, exact_path


def border(width, height):
    return sorted(
        {(x, 0) for x in range(width + 1)}
        | {(x, height) for x in range(width + 1)}
        | {(0, y) for y in range(height + 1)}
        | {(width, y) for y in range(height + 1)}
    )


def is_corner_path(path, a, b):
    return (
        path.corners[0] == a
        and path.corners[-1] == b
        and all(abs(p[0] - q[0]) + abs(p[1] - q[1]) == 1 for p, q in itertools.pairwise(path.corners))
    )


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(1, 9), st.integers(0, 2**32 - 1), st.data())
def test_the_cut_costs_exactly_what_the_exact_search_costs(width, height, seed, data):
    rng = np.random.default_rng(seed)
    hazard = rng.exponential(1.0, (width, height)) * rng.integers(0, 2, (width, height))  # patchy risk
    lattice = CornerLattice.from_hazard(hazard, scale=rng.uniform(0.2, 2.0), length_weight=0.05)
    corners = border(width, height)
    a, b = data.draw(st.lists(st.sampled_from(corners), min_size=2, max_size=2, unique=True))
    cut, exact = cut_path(lattice, a, b), exact_path(lattice, a, b)
    assert cut.cost_units == exact.cost_units
    for path in (cut, exact):
        assert is_corner_path(path, a, b)
        assert lattice.path_units(path.corners) == path.cost_units
        assert path.cost == path.cost_units / QUANTUM


def test_without_risk_the_path_is_a_manhattan_shortest_one():
    lattice = CornerLattice.from_hazard(np.zeros((12, 7)), length_weight=0.05)
    for a, b in (((0, 0), (12, 7)), ((3, 0), (9, 7)), ((0, 2), (0, 6))):
        path = cut_path(lattice, a, b)
        manhattan = abs(a[0] - b[0]) + abs(a[1] - b[1])
        assert path.cost_units == manhattan * round(0.05 * QUANTUM)
        assert len(path.corners) == manhattan + 1


def test_the_cut_finds_the_gap_in_a_wall_of_risk():
    hazard = np.zeros((20, 20))
    hazard[:, 10] = 40.0
    hazard[16:18, 10] = 0.0  # a gap two cells wide: the edge between them is safe
    lattice = CornerLattice.from_hazard(hazard)
    path = cut_path(lattice, (5, 0), (5, 20))
    # it crosses the wall's row on the corners between the two gap cells
    crossing = [c for c in path.corners if c[1] in (10, 11)]
    assert crossing and all(x == 17 for x, _ in crossing)
    assert path.cost == pytest.approx(44 * 0.05)  # 12 cells east, 20 north, 12 west: no risk
    assert path.cost_units == exact_path(lattice, (5, 0), (5, 20)).cost_units


def test_bad_corners_and_costs_are_refused():
    lattice = CornerLattice.from_hazard(np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"start corner \(2, 1\) is not on the border of the 4x3 grid"):
        cut_path(lattice, (2, 1), (4, 3))
    with pytest.raises(ValueError, match=r"goal corner \(9, 0\) is outside the corners of the 4x3 grid"):
        exact_path(lattice, (0, 0), (9, 0))
    with pytest.raises(ValueError, match="the same corner"):
        cut_path(lattice, (0, 0), (0, 0))
    with pytest.raises(ValueError, match="need scale > 0"):
        CornerLattice.from_hazard(np.zeros((2, 2)), scale=0)
    with pytest.raises(ValueError, match="not neighbours"):
        lattice.edge_units((0, 0), (1, 1))
