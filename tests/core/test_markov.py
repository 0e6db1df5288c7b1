"""The fuzzy Markov update-time predictor (seed 000 eq. 5-16)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.comms.markov import FuzzyMarkovPredictor, IntervalStates, UpdateTimePredictor

STATES = IntervalStates((1, 3, 6, 10))


def test_fuzzy_states_follow_eq_5():
    # l_0 = 0 < t <= 1: state 0; 1 < t <= 3: 1; 3 < t <= 6: 2; t > 6 (incl. >= 10): 3
    assert [STATES.state(t) for t in (0, 1, 2, 3, 4, 6, 7, 10, 11, 500)] == [0, 0, 1, 1, 2, 2, 3, 3, 3, 3]
    assert [STATES.horizon(j) for j in range(4)] == [1, 3, 6, 10]
    with pytest.raises(ValueError, match="increase strictly"):
        IntervalStates((1, 3, 3))
    with pytest.raises(ValueError, match="positive"):
        IntervalStates((0, 2))


def test_counts_and_estimates_equal_a_hand_computation():
    """Intervals 1 2 2 5 1 2 5 -> states 0 1 1 2 0 1 2."""
    p = FuzzyMarkovPredictor(STATES, max_order=2, order=1)
    for t in (1, 2, 2, 5, 1, 2, 5):
        p.update(t)
    # first-order transitions: 0->1, 1->1, 1->2, 2->0, 0->1, 1->2
    expected1 = np.zeros((4, 4), int)
    for i, j in ((0, 1), (1, 1), (1, 2), (2, 0), (0, 1), (1, 2)):
        expected1[i, j] += 1
    np.testing.assert_array_equal(p.counts[1], expected1)
    # eq. 13: p(1 -> j) = n_1j / sum_s n_1s = [0, 1/3, 2/3, 0]
    np.testing.assert_allclose(p.transition_probabilities(1, (1,)), [0, 1 / 3, 2 / 3, 0])
    # second order (eq. 14-15): (0,1)->1, (1,1)->2, (1,2)->0, (2,0)->1, (0,1)->2
    assert p.counts[2][0, 1].tolist() == [0, 1, 1, 0]
    assert p.counts[2][1, 2].tolist() == [1, 0, 0, 0]
    assert int(p.counts[2].sum()) == 5
    np.testing.assert_array_equal(p.counts[0], [2, 3, 2, 0])  # order 0: state frequencies
    # A context never seen has the documented uniform prior.
    np.testing.assert_allclose(p.transition_probabilities(1, (3,)), [0.25] * 4)
    # eq. 16 after the last state (2): only 2 -> 0 was seen.
    prediction = p.predict()
    assert (prediction.state, prediction.horizon, prediction.order) == (0, 1, 1)


def test_ties_go_to_the_longer_interval_and_empty_history_is_uniform():
    p = FuzzyMarkovPredictor(STATES, order=1)
    first = p.predict()
    assert first.probabilities == (0.25,) * 4 and first.state == 3 and first.horizon == 10
    for t in (1, 2, 1, 5):  # states 0 1 0 2: from 0 -> 1 once and -> 2 once: a tie
        p.update(t)
    p.update(1)  # now in state 0
    assert p.predict().state == 2


def random_chain(order, q, steps, rng):
    """A chain of the given order whose transition rows are far from uniform."""
    shape = (q,) * order + (q,)
    matrix = rng.dirichlet(np.full(q, 0.3), size=shape[:-1])
    states = list(rng.integers(0, q, size=order))
    for _ in range(steps):
        ctx = tuple(states[len(states) - order :]) if order else ()
        states.append(int(rng.choice(q, p=matrix[ctx])))
    return matrix, states


# Interval values that land in each of STATES' four states.
REPRESENTATIVE = (1, 2, 5, 8)


def feed(predictor, states):
    for s in states:
        predictor.update(REPRESENTATIVE[s])


@pytest.mark.parametrize("order", [1, 2])
def test_estimates_converge_to_the_true_transition_matrix(order):
    rng = np.random.default_rng(order)
    matrix, states = random_chain(order, 4, 60_000, rng)
    p = FuzzyMarkovPredictor(STATES, max_order=2, order=order)
    feed(p, states)
    estimated = np.array([p.transition_probabilities(order, ctx) for ctx in np.ndindex(*(4,) * order)]).reshape(
        matrix.shape
    )
    assert np.abs(estimated - matrix).max() < 0.03


@pytest.mark.parametrize("true_order", [0, 1, 2])
def test_order_selection_recovers_the_true_order(true_order):
    rng = np.random.default_rng(10 + true_order)
    _, states = random_chain(true_order, 4, 3000, rng)
    p = FuzzyMarkovPredictor(STATES, max_order=2)
    feed(p, states)
    assert p.select_order() == true_order
    assert p.order == true_order  # the running selection agrees


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=0, max_size=60), st.integers(1, 3))
def test_laws_counts_add_up_and_probabilities_are_distributions(intervals, max_order):
    p = FuzzyMarkovPredictor(STATES, max_order=max_order)
    for t in intervals:
        p.update(t)
    for n in range(max_order + 1):
        assert int(p.counts[n].sum()) == max(len(intervals) - n, 0)  # one transition per interval after n
    prediction = p.predict()
    assert sum(prediction.probabilities) == pytest.approx(1.0)
    assert prediction.probabilities[prediction.state] == max(prediction.probabilities)
    assert prediction.horizon == STATES.horizon(prediction.state)
    assert prediction.order <= min(max_order, len(intervals))


def test_update_time_predictor_counts_intervals_between_updates():
    u = UpdateTimePredictor(FuzzyMarkovPredictor(STATES, order=1))
    for step in (0, 1, 2, 2, 3, 8, 9, 10, 15):  # a repeat at step 2 is one update
        u.heard(step)
    # intervals 1 1 1 5 1 1 5 -> states 0 0 0 2 0 0 2; after 2 only 2 -> 0 was seen
    assert int(u.predictor.counts[0].sum()) == 7
    assert u.predictor.predict().state == 0
    assert u.horizon(15) == 1
    assert u.horizon(19) == 4  # four silent steps already: the horizon is at least that


def test_oracle_distributions_by_hand():
    from uav_coop.comms.channels import GilbertElliottSpec
    from uav_coop.comms.oracle import (
        bernoulli_state_distribution,
        gilbert_elliott_state_distribution,
        most_likely,
    )

    states = IntervalStates((1, 3))  # t = 1 | t >= 2
    # Bernoulli p = 0.3: P(T = 1) = 0.7, the rest 0.3.
    np.testing.assert_allclose(bernoulli_state_distribution(0.3, states), [0.7, 0.3])
    # Gilbert-Elliott from good: the chain moves first, then the message is sent:
    # P(T = 1) = (1 - p_gb)(1 - l_g) + p_gb (1 - l_b) = 0.9 * 0.9 + 0.1 * 0.2 = 0.83.
    ge = GilbertElliottSpec(p_good_to_bad=0.1, p_bad_to_good=0.4, loss_good=0.1, loss_bad=0.8)
    np.testing.assert_allclose(gilbert_elliott_state_distribution(ge, states, False), [0.83, 0.17])
    # From bad: 0.4 * 0.9 + 0.6 * 0.2 = 0.48 -> the longer state is as likely as not: tie rule.
    from_bad = gilbert_elliott_state_distribution(ge, states, True)
    np.testing.assert_allclose(from_bad, [0.48, 0.52])
    assert most_likely(from_bad) == 1 and most_likely(np.array([0.5, 0.5])) == 1


def test_learned_predictor_catches_up_with_the_oracle_on_a_bursty_link():
    from uav_coop.studies.predictor import BENCH_MODELS, score

    scores = score(BENCH_MODELS[2], n_intervals=400, seeds=6, seed=3)
    learned, oracle = scores["learned"], scores["oracle"]
    assert oracle.accuracy(200) - learned.accuracy(200) < 0.03
    assert learned.accuracy(0, 20) < learned.accuracy(200)  # it learns
    again = score(BENCH_MODELS[2], n_intervals=400, seeds=6, seed=3)["learned"]
    np.testing.assert_array_equal(again.hits, learned.hits)  # deterministic in the seed
