"""Statistics for Monte Carlo studies: intervals on what a study estimates, paired tests
between planners flown on the same configurations (common random numbers), and the
Kaplan-Meier curve of "all targets found by step t".

Pure functions of the study's rows; every random choice (the bootstrap) takes a seed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

#: Two-sided 95 % normal quantile.
Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default); ``(0, 1)`` for
    ``n == 0``. Unlike the normal interval it stays in [0, 1] and is not empty at 0 % or
    100 %."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in 0..{n}, got {successes}")
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # at 0 and n successes the bound is exactly 0 (1); rounding would leave it a hair off
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def bootstrap_mean_interval(
    values: ArrayLike, seed: int, resamples: int = 2000, level: float = 0.95
) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean of ``values`` (``resamples`` resamples drawn
    with a generator seeded by ``seed``). One value: a zero-width interval at it."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("no values")
    if x.size == 1:
        return float(x[0]), float(x[0])
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return float(lo), float(hi)


@dataclass(frozen=True)
class PairedComparison:
    """Planner ``a`` against planner ``b`` on the same ``n`` configurations of one level.

    ``mean_step_difference``: mean of a's steps minus b's (negative: a is faster).
    ``wilcoxon_p``: two-sided Wilcoxon signed-rank test of the step differences (1.0 when
    they are all zero). ``a_only``/``b_only``: configurations where only one of the two found
    every target; ``mcnemar_p``: the exact two-sided McNemar test on them."""

    a: str
    b: str
    level: float
    n: int
    mean_step_difference: float
    wilcoxon_p: float
    a_only: int
    b_only: int
    mcnemar_p: float


def paired_comparison(
    a: str, b: str, level: float, a_steps: Sequence[float], b_steps: Sequence[float],
    a_found: Sequence[bool], b_found: Sequence[bool],
) -> PairedComparison:  # fmt: skip
    """Compare two planners' missions on the same configurations (index k: configuration k)."""
    n = len(a_steps)
    if not (len(b_steps) == len(a_found) == len(b_found) == n) or n == 0:
        raise ValueError("a paired comparison needs the same, non-empty set of configurations for both")
    diff = np.asarray(a_steps, dtype=float) - np.asarray(b_steps, dtype=float)
    wilcoxon_p = 1.0 if not np.any(diff) else float(sps.wilcoxon(diff, zero_method="wilcox").pvalue)
    a_only = sum(1 for x, y in zip(a_found, b_found, strict=True) if x and not y)
    b_only = sum(1 for x, y in zip(a_found, b_found, strict=True) if y and not x)
    discordant = a_only + b_only
    mcnemar_p = 1.0 if discordant == 0 else float(sps.binomtest(a_only, discordant, 0.5).pvalue)
    return PairedComparison(a, b, level, n, float(diff.mean()), wilcoxon_p, a_only, b_only, mcnemar_p)


def kaplan_meier(times: Sequence[float], events: Sequence[bool]) -> tuple[list[float], list[float]]:
    """Kaplan-Meier estimate of P(the event has happened by t): ``events[k]`` says whether
    mission k's event (all targets found) happened at ``times[k]``; if not, the mission is
    censored there (it ran to k_max). Returns the event times and the estimate just after
    each, a step function that starts at 0."""
    if len(times) != len(events):
        raise ValueError("times and events differ in length")
    order = sorted(zip(times, events, strict=True))
    at_risk = len(order)
    survival = 1.0
    xs: list[float] = []
    ys: list[float] = []
    k = 0
    while k < len(order):
        t = order[k][0]
        happened = censored = 0
        while k < len(order) and order[k][0] == t:
            happened += order[k][1]
            censored += not order[k][1]
            k += 1
        if happened:
            survival *= 1 - happened / at_risk
            xs.append(float(t))
            ys.append(1 - survival)
        at_risk -= happened + censored
    return xs, ys
