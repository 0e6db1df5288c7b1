"""The Monte Carlo statistics: intervals, paired tests and the Kaplan-Meier estimate."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop.studies.stats import bootstrap_mean_interval, kaplan_meier, paired_comparison, wilson_interval


def test_wilson_interval_matches_known_values_and_stays_in_the_unit_interval():
    lo, hi = wilson_interval(28, 50)
    assert (round(lo, 3), round(hi, 3)) == (0.423, 0.688)  # textbook value for 28/50
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert 0.0 < wilson_interval(0, 10)[1] < 0.3 and 0.7 < wilson_interval(10, 10)[0] < 1.0
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match=r"successes must be in 0\.\.5"):
        wilson_interval(6, 5)


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_interval_contains_the_observed_share_and_narrows_with_more_data(case):
    k, n = case
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    lo4, hi4 = wilson_interval(4 * k, 4 * n)
    assert hi4 - lo4 < hi - lo


def test_the_bootstrap_is_seeded_covers_the_mean_and_collapses_on_constant_data():
    values = [12, 15, 18, 40, 95, 130, 625, 22, 31, 17]
    a, b = bootstrap_mean_interval(values, seed=3), bootstrap_mean_interval(values, seed=3)
    assert a == b and a != bootstrap_mean_interval(values, seed=4)
    assert a[0] < np.mean(values) < a[1]
    assert bootstrap_mean_interval([7.0] * 20, seed=1) == (7.0, 7.0)
    assert bootstrap_mean_interval([5.0], seed=1) == (5.0, 5.0)


def test_paired_comparison_tells_a_consistent_difference_and_not_a_tie():
    rng = np.random.default_rng(0)
    b = rng.integers(30, 300, size=40).astype(float)
    faster = paired_comparison("new", "old", 1.0, b - 10 - rng.integers(0, 5, size=40), b, [True] * 40, [True] * 40)
    assert faster.mean_step_difference < -10 and faster.wilcoxon_p < 0.01 and faster.mcnemar_p == 1.0
    tie = paired_comparison("x", "y", 1.0, b, b, [True] * 40, [True] * 40)
    assert tie.wilcoxon_p == 1.0 and tie.mean_step_difference == 0.0
    found = paired_comparison("x", "y", 2.0, b, b, [True] * 12 + [False] * 28, [False] * 40)
    assert (found.a_only, found.b_only) == (12, 0) and found.mcnemar_p < 0.001
    with pytest.raises(ValueError, match="same, non-empty set"):
        paired_comparison("x", "y", 1.0, [1.0], [1.0, 2.0], [True], [True, True])


def test_kaplan_meier_with_censoring_by_hand():
    # at 5: 1 of 5 found; 1 censored; at 7: 1 of 3; at 10: 1 of 2 (the other censored there)
    xs, ys = kaplan_meier([5, 5, 7, 10, 10], [True, False, True, True, False])
    assert xs == [5.0, 7.0, 10.0]
    assert ys == pytest.approx([0.2, 1 - 0.8 * 2 / 3, 1 - 0.8 * 2 / 3 * 0.5])
    assert kaplan_meier([625, 625], [False, False]) == ([], [])


@given(st.lists(st.integers(1, 50), min_size=1, max_size=40))
def test_without_censoring_kaplan_meier_is_the_empirical_distribution(times):
    xs, ys = kaplan_meier(times, [True] * len(times))
    assert xs == sorted(set(float(t) for t in times))
    for x, y in zip(xs, ys, strict=True):
        assert y == pytest.approx(sum(t <= x for t in times) / len(times))
    assert all(a <= b for a, b in itertools.pairwise(ys))
