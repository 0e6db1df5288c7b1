"""The adaptive fuzzy Markov-chain predictor of the next information update (seed 000 §3).

A receiver watches the intervals between updates from one teammate (or the ground link),
puts each interval into a fuzzy state (eq. 5), counts the state transitions of a Markov
chain of order 1, 2 or n (eq. 6–15), and predicts the next state by maximum likelihood
(eq. 16); the worst case of that state, ``t = l_j``, is the horizon over which OLFO must
predict the teammate without news.

Choices the paper leaves open, made here:

* **Before any data** a context (the last ``n`` states) whose row of counts is empty has
  the uniform distribution: the prior of an uninformed receiver. Eq. 13–14 hold exactly
  for every row with data.
* **Ties** in eq. 16 go to the longer interval: predicting a longer silence is the safe
  error for OLFO (it predicts the teammate further ahead, it does not assume news).
* **Short history**: while fewer than ``n`` states have been seen, the highest order the
  history supports is used (order 0: the marginal state frequencies).
* **Order selection** from data (the paper cites a hypothesis test): the Bayesian
  information criterion ``BIC_n = −2·ln L_n + Q^n·(Q−1)·ln N`` over orders ``0..n_max``;
  every order's counts are kept, so an update costs O(n_max) and a selection
  O(Q^(n_max+1)) — done every ``reselect_every`` updates, not per update.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class IntervalStates:
    """Seed 000 eq. 5: thresholds ``l_1 < l_2 < … < l_max`` (steps). An interval ``t`` is in
    state ``j`` (0-based here) when ``l_{j−1} < t ≤ l_j`` with ``l_0 = 0`` (so ``t = 0``, two
    updates in one step, is state 0), and in the last state when ``t > l_{max−1}``,
    including ``t ≥ l_max``. ``N_Q = len(thresholds)`` states."""

    thresholds: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.thresholds:
            raise ValueError("interval thresholds: need at least one")
        if any(b <= a for a, b in zip(self.thresholds, self.thresholds[1:], strict=False)):
            raise ValueError(f"interval thresholds must increase strictly, got {list(self.thresholds)}")
        if self.thresholds[0] <= 0:
            raise ValueError(f"interval thresholds must be positive, got {list(self.thresholds)}")

    @property
    def count(self) -> int:
        return len(self.thresholds)

    def state(self, interval: float) -> int:
        for j, limit in enumerate(self.thresholds[:-1]):
            if interval <= limit:
                return j
        return len(self.thresholds) - 1

    def horizon(self, state: int) -> float:
        """The worst case of ``state`` (eq. 16's ``t = l_j``): its upper threshold."""
        return self.thresholds[state]


@dataclass(frozen=True)
class Prediction:
    state: int  # the maximum-likelihood next state j* (eq. 16)
    horizon: float  # its worst case l_{j*}, steps
    probabilities: tuple[float, ...]  # p̂ of every next state given the current context
    order: int  # the chain order used


class FuzzyMarkovPredictor:
    """Counts of the interval-state chain of every order ``0..max_order`` (eq. 13–15), and the
    prediction of eq. 16 with the order fixed or selected by BIC (``order=None``)."""

    def __init__(
        self, states: IntervalStates, max_order: int = 2, order: int | None = None, reselect_every: int = 20
    ) -> None:
        if max_order < 1:
            raise ValueError(f"max_order must be at least 1, got {max_order}")
        if order is not None and not 0 <= order <= max_order:
            raise ValueError(f"order must be in 0..{max_order}, got {order}")
        self.states = states
        self.max_order = max_order
        self.fixed_order = order
        self.reselect_every = max(1, reselect_every)
        q = self._q = states.count
        # The counts of every order, row-major flat Python ints: one update is a few list
        # increments, where NumPy's scalar indexing cost 5 µs (a UAV updates one predictor per
        # teammate heard, 4,032 a step at 64 UAVs). ``counts`` gives them as arrays.
        self._flat: list[list[int]] = [[0] * q ** (n + 1) for n in range(max_order + 1)]
        self.history: deque[int] = deque(maxlen=max_order)
        self.updates = 0
        self._selected = 1 if order is None else order

    # --- eq. 13–15 ------------------------------------------------------------------------
    def update(self, interval: float) -> int:
        """Add one observed interval (steps); returns its state. O(max_order)."""
        j = self.states.state(interval)
        ctx, q = tuple(self.history), self._q
        for n in range(min(len(ctx), self.max_order) + 1):
            row = 0
            for state in ctx[len(ctx) - n :]:
                row = row * q + state
            self._flat[n][row * q + j] += 1
        self.history.append(j)
        self.updates += 1
        if self.fixed_order is None and self.updates % self.reselect_every == 0:
            self._selected = self.select_order()
        return j

    @property
    def counts(self) -> list[NDArray[np.int64]]:
        """``counts[n][i_1, …, i_n, j]``: transitions from context (i_1..i_n) (oldest first) to j."""
        q = self._q
        return [np.array(f, dtype=np.int64).reshape((q,) * (n + 1)) for n, f in enumerate(self._flat)]

    def transition_probabilities(self, order: int, context: tuple[int, ...]) -> NDArray[np.float64]:
        """``p̂(· | context)``, eq. 13 (order 1) / 14 (order 2) / the same for order n; uniform
        for a context never seen. ``context`` holds the last ``order`` states, oldest first."""
        q, start = self._q, 0
        for state in context:
            start = start * q + state
        row = self._flat[order][start * q : start * q + q]
        total = sum(row)
        return np.array(row, dtype=np.float64) / total if total > 0 else np.full(q, 1.0 / q)

    # --- order selection -----------------------------------------------------------------
    def log_likelihood(self, order: int) -> float:
        """``ln L`` of the observed transitions under the ML estimates of ``order``."""
        c = np.array(self._flat[order], dtype=np.float64).reshape(-1, self._q)
        totals = c.sum(axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = np.where(c > 0, c * np.log(c / np.where(totals > 0, totals, 1.0)), 0.0)
        return float(terms.sum())

    def bic(self, order: int) -> float:
        samples = sum(self._flat[order])
        q = self.states.count
        parameters = q**order * (q - 1)
        return float(-2.0 * self.log_likelihood(order) + parameters * math.log(max(samples, 1)))

    def select_order(self) -> int:
        """The order of least BIC among ``0..max_order`` that the history supports; ties go to
        the lower order."""
        usable = [n for n in range(self.max_order + 1) if any(self._flat[n])]
        if not usable:
            return 0
        return int(min(usable, key=lambda n: (self.bic(n), n)))

    @property
    def order(self) -> int:
        return self._selected if self.fixed_order is None else self.fixed_order

    # --- eq. 16 ---------------------------------------------------------------------------
    def predict(self) -> Prediction:
        """The maximum-likelihood next state given the last states, and its horizon."""
        order = min(self.order, len(self.history))
        ctx = tuple(self.history)[len(self.history) - order :] if order else ()
        p = self.transition_probabilities(order, ctx)
        best = int(np.flatnonzero(p == p.max())[-1])  # ties: the longer interval
        return Prediction(best, self.states.horizon(best), tuple(float(x) for x in p), order)


class UpdateTimePredictor:
    """One receiver's predictor for one link: fed the steps at which news from that sender
    arrived, it predicts the interval until the next (seed 000 §3.4)."""

    def __init__(self, predictor: FuzzyMarkovPredictor) -> None:
        self.predictor = predictor
        self.last_update: int | None = None

    def heard(self, step: int) -> None:
        """News arrived at ``step`` (several in one step count once)."""
        if self.last_update is not None and step > self.last_update:
            self.predictor.update(step - self.last_update)
        if self.last_update is None or step > self.last_update:
            self.last_update = step

    def horizon(self, now: int) -> float:
        """Steps from the last update over which to predict the sender at ``now``: the
        predicted interval's worst case, or the silence so far if that is already longer."""
        h = self.predictor.predict().horizon
        return h if self.last_update is None else max(h, float(now - self.last_update))
