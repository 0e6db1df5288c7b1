"""Prior map (eq. 2), sensor update (eq. 5), flattening and distance functions (eq. 10)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop.search.maps import Peak, SearchBelief, argmax_cell, distance_function, prior_map


def brute_distance(sites, w, h):
    pts = [(x, y) for x in range(w) for y in range(h) if sites[x, y]]
    out = np.empty((w, h))
    for x in range(w):
        for y in range(h):
            out[x, y] = min(math.hypot(x - sx, y - sy) for sx, sy in pts)
    return out


cell_sets = st.tuples(st.integers(2, 14), st.integers(2, 14)).flatmap(
    lambda wh: st.tuples(
        st.just(wh), st.lists(st.tuples(st.integers(0, wh[0] - 1), st.integers(0, wh[1] - 1)), min_size=1, max_size=30)
    )
)


@given(cell_sets)
def test_distance_function_equals_brute_force(data):
    (w, h), cells = data
    sites = np.zeros((w, h), bool)
    for c in cells:
        sites[c] = True
    np.testing.assert_array_equal(distance_function(sites), brute_distance(sites, w, h))


@given(cell_sets, st.lists(st.tuples(st.integers(0, 13), st.integers(0, 13)), max_size=20))
def test_incremental_and_expanded_distance_equal_brute_force(data, extra):
    (w, h), cells = data
    belief = SearchBelief([Peak((0, 0), 1.0, 2.0)], w, h)
    sites = np.zeros((w, h), bool)
    for i, c in enumerate(cells):
        belief.sense(c, None)
        sites[c] = True
        if i % 3 == 0:  # interleave reads so the incremental path is exercised
            np.testing.assert_array_equal(belief.distance(), brute_distance(sites, w, h))
    np.testing.assert_array_equal(belief.distance(), brute_distance(sites, w, h))
    extra = [(x % w, y % h) for x, y in extra]
    expanded_sites = sites.copy()
    for c in extra:
        expanded_sites[c] = True
    np.testing.assert_array_equal(belief.distance(extra), brute_distance(expanded_sites, w, h))
    # Asking for D^i must not change D itself.
    np.testing.assert_array_equal(belief.distance(), brute_distance(sites, w, h))


def test_prior_map_is_the_sum_of_gaussian_peaks():
    peaks = [Peak((3, 4), 3.0, 2.0), Peak((8, 1), 1.0, 4.0)]
    mp = prior_map(peaks, 10, 6)
    x, y = 5, 2
    expected = 3 * math.exp(-((x - 3) ** 2 + (y - 4) ** 2) / 4) + math.exp(-((x - 8) ** 2 + (y - 1) ** 2) / 16)
    assert mp[x, y] == pytest.approx(expected, rel=1e-12)
    assert mp[3, 4] == pytest.approx(3 + math.exp(-(25 + 9) / 16))


def test_sensor_update_zeroes_sensed_cells_and_flattening_removes_the_peak():
    peaks = [Peak((2, 2), 3.0, 2.0), Peak((7, 7), 2.0, 2.0)]
    belief = SearchBelief(peaks, 10, 10)
    before = belief.prior().copy()
    belief.sense((2, 2), None)  # reading 0: Mp ← Mp ⊙ Ms
    after = belief.prior()
    assert after[2, 2] == 0.0
    mask = np.ones((10, 10), bool)
    mask[2, 2] = False
    np.testing.assert_array_equal(after[mask], before[mask])
    belief.sense((7, 6), 1)  # reading 1 on peak 1's target: the whole peak goes
    flattened = belief.prior()
    expected = prior_map([peaks[0]], 10, 10)
    expected[2, 2] = 0.0
    np.testing.assert_allclose(flattened, expected, rtol=0, atol=1e-15)
    assert belief.remaining_peaks == [0]
    assert belief.visited[7, 6] and belief.visited[2, 2]


def test_expanded_prior_deletes_claimed_peaks():
    peaks = [Peak((2, 2), 3.0, 2.0), Peak((7, 7), 2.0, 2.0), Peak((2, 8), 1.0, 2.0)]
    belief = SearchBelief(peaks, 10, 10)
    belief.sense((5, 5), None)
    mp1 = belief.prior(excluding=[0])
    expected = prior_map(peaks[1:], 10, 10)
    expected[5, 5] = 0
    np.testing.assert_allclose(mp1, expected, rtol=0, atol=1e-15)
    assert argmax_cell(belief.prior(excluding=[0, 1]), (0, 0)) == (2, 8)


def test_argmax_ties_go_to_the_nearest_cell_then_the_lowest_index():
    merit = np.zeros((5, 5))
    merit[0, 4] = merit[4, 0] = merit[4, 4] = 1.0
    assert argmax_cell(merit, (3, 3)) == (4, 4)
    assert argmax_cell(merit, (2, 2)) == (0, 4)  # three at equal distance: lowest (x, y)
