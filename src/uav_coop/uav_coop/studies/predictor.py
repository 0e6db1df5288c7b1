"""Scoring the fuzzy Markov update-time predictor against the oracle (issue: intermittent
communication, item 6a).

One directed link carries one message per step (a UAV radios every step). The learned
predictor sees only the delivery steps; the oracle knows the channel's model, parameters
and hidden state (:mod:`uav_coop.comms.oracle`). Before each interval both predict its
fuzzy state (eq. 16); afterwards the interval is revealed. Scores, per interval index and
averaged over seeds: the fraction predicted right, and the mean absolute horizon error
``|l_{j*} − t|`` (steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop.comms.channels import (
    BernoulliChannel,
    Channel,
    GilbertElliottChannel,
    GilbertElliottSpec,
    Transmission,
)
from uav_coop.comms.markov import FuzzyMarkovPredictor, IntervalStates
from uav_coop.comms.oracle import (
    bernoulli_state_distribution,
    gilbert_elliott_state_distribution,
    most_likely,
)

#: Default fuzzy thresholds (steps): news next step, within 3, 6, 12, or later.
DEFAULT_THRESHOLDS = (1.0, 3.0, 6.0, 12.0)


@dataclass(frozen=True)
class LinkModel:
    """The channel under test: Bernoulli (``loss``) or Gilbert–Elliott (``ge``)."""

    name: str
    loss: float | None = None
    ge: GilbertElliottSpec | None = None

    def channel(self, rng: np.random.Generator) -> Channel:
        if self.ge is not None:
            return GilbertElliottChannel(self.ge, rng)
        assert self.loss is not None
        return BernoulliChannel(self.loss, rng)

    def oracle(self, states: IntervalStates, channel: Channel) -> int:
        """The oracle's eq. 16 right after a delivery on ``channel``."""
        if self.ge is not None:
            assert isinstance(channel, GilbertElliottChannel)
            return most_likely(gilbert_elliott_state_distribution(self.ge, states, bool(channel.bad)))
        assert self.loss is not None
        return most_likely(bernoulli_state_distribution(self.loss, states))


@dataclass
class Scores:
    """Per interval index (rows: seeds): 1 where the predicted state was right, and the
    absolute horizon error (steps)."""

    hits: NDArray[np.float64]
    horizon_errors: NDArray[np.float64]

    def accuracy(self, start: int, stop: int | None = None) -> float:
        return float(self.hits[:, start:stop].mean())

    def horizon_mae(self, start: int, stop: int | None = None) -> float:
        return float(self.horizon_errors[:, start:stop].mean())


def score(
    model: LinkModel,
    n_intervals: int,
    seeds: int,
    states: IntervalStates | None = None,
    max_order: int = 2,
    order: int | None = None,
    seed: int = 0,
) -> dict[str, Scores]:
    """``{"learned": Scores, "oracle": Scores}`` over ``seeds`` independent links, each
    until ``n_intervals`` intervals were seen. Deterministic in ``seed``."""
    states = states or IntervalStates(DEFAULT_THRESHOLDS)
    shape = (seeds, n_intervals)
    out = {name: Scores(np.zeros(shape), np.zeros(shape)) for name in ("learned", "oracle")}
    for s in range(seeds):
        channel = model.channel(np.random.default_rng([seed, s]))
        learned = FuzzyMarkovPredictor(states, max_order=max_order, order=order)
        step, seen = 0, -1  # seen: intervals completed; -1 until the first delivery
        guess = {"learned": 0, "oracle": 0}
        last = 0
        while seen < n_intervals:
            delivered = channel.transmit(Transmission(0, 1, step, 0.0)).delivered
            if delivered:
                if seen >= 0:
                    t = step - last
                    actual = states.state(t)
                    for name, g in guess.items():
                        out[name].hits[s, seen] = float(g == actual)
                        out[name].horizon_errors[s, seen] = abs(states.horizon(g) - t)
                    learned.update(t)
                seen += 1
                last = step
                guess = {"learned": learned.predict().state, "oracle": model.oracle(states, channel)}
            step += 1
    return out


#: The channels of the committed benchmark: two bursty (Gilbert–Elliott) and one Bernoulli.
BENCH_MODELS = (
    LinkModel("Gilbert–Elliott, 50 % loss, bursts of 5", ge=GilbertElliottSpec(0.2, 0.2, 0.0, 1.0)),
    LinkModel("Gilbert–Elliott, 25 % loss, bursts of 10", ge=GilbertElliottSpec(0.0333, 0.1, 0.0, 1.0)),
    LinkModel("Gilbert–Elliott, 40 % loss, leaky", ge=GilbertElliottSpec(0.1, 0.2, 0.1, 0.9)),
    LinkModel("Bernoulli, 50 % loss", loss=0.5),
)
