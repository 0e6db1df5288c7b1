"""The oracle update-time predictor: it knows the true channel (its model, its parameters
and, for Gilbert–Elliott, the hidden state at the last delivery), so it predicts the next
interval's fuzzy state (seed 000 eq. 5) from the exact distribution. It is the yardstick of
the learned :class:`uav_coop.comms.markov.FuzzyMarkovPredictor`.

Setting: one message per step on the link (as every UAV radios every step); the interval
``T`` is the number of steps from one delivery to the next.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop.comms.channels import GilbertElliottSpec
from uav_coop.comms.markov import IntervalStates

#: Intervals summed explicitly before the rest goes to the last state in one term.
MAX_TERMS = 10_000


def _bucket(interval_probabilities: NDArray[np.float64], states: IntervalStates) -> NDArray[np.float64]:
    """``P(T = t)`` for ``t = 1..len`` → probability of each fuzzy state; the mass beyond
    the explicit terms belongs to the last state."""
    out = np.zeros(states.count)
    for t, p in enumerate(interval_probabilities, start=1):
        out[states.state(t)] += p
    out[-1] += max(0.0, 1.0 - float(out.sum()))
    return out


def bernoulli_state_distribution(loss: float, states: IntervalStates) -> NDArray[np.float64]:
    """Independent loss ``p``: ``T`` is geometric, ``P(T = t) = (1 − p)·p^(t−1)``."""
    horizon = int(states.thresholds[-1]) + 1
    t = np.arange(1, horizon + 1)
    return _bucket(np.asarray((1.0 - loss) * loss ** (t - 1.0), dtype=np.float64), states)


def gilbert_elliott_state_distribution(
    spec: GilbertElliottSpec, states: IntervalStates, bad_at_last_delivery: bool
) -> NDArray[np.float64]:
    """``P(state of T)`` given the channel state at the last delivery, by the forward
    recursion: ``α_0 = e_state``; per step the chain moves (matrix ``P``), then the message
    is delivered with ``1 − loss(state)``: ``P(T = t) = Σ_c (α_{t−1}P)_c (1 − loss_c)`` and
    ``α_t = (α_{t−1}P) ⊙ loss``."""
    move = np.array([[1.0 - spec.p_good_to_bad, spec.p_good_to_bad], [spec.p_bad_to_good, 1.0 - spec.p_bad_to_good]])
    loss = np.array([spec.loss_good, spec.loss_bad])
    alpha = np.array([0.0, 1.0]) if bad_at_last_delivery else np.array([1.0, 0.0])
    terms = []
    horizon = int(states.thresholds[-1]) + 1
    for _ in range(min(horizon, MAX_TERMS)):
        alpha = alpha @ move
        terms.append(float(alpha @ (1.0 - loss)))
        alpha = alpha * loss
    return _bucket(np.array(terms), states)


def most_likely(distribution: NDArray[np.float64]) -> int:
    """Eq. 16 on a known distribution; ties go to the longer interval, as the learned one."""
    return int(np.flatnonzero(distribution == distribution.max())[-1])
