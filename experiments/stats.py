"""Statistics of results: Wilson intervals for success rates, bootstrap intervals for mean
errors, and the exact McNemar test for paired successes on the same situations."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

Z_95 = 1.959963984540054
"""Two-sided 95% standard normal quantile."""


class Interval(NamedTuple):
    """A proportion with its confidence interval, all in [0, 1]."""

    rate: float
    low: float
    high: float


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> Interval:
    """Success rate ``k/n`` with the Wilson score interval (Wilson 1927).

    ``centre = (p + z^2/2n) / (1 + z^2/n)``,
    ``half = z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n)``. Unlike the normal approximation it
    stays inside [0, 1] and is not degenerate at 0% or 100%.

    Args:
        successes: number of successful trials, ``0 <= successes <= trials``.
        trials: number of trials, ``> 0``.
        z: standard normal quantile (1.96 for 95%).

    Raises:
        ValueError: if the counts are inconsistent.
    """
    if trials <= 0:
        raise ValueError(f"trials must be positive, got {trials}.")
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must be in [0, {trials}], got {successes}.")
    n = float(trials)
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    # Exact at the ends: rounding would otherwise put k = 0 (or n) a hair off 0 (or 1).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return Interval(p, low, high)


def bootstrap_mean_interval(
    values: Sequence[float], rng: np.random.Generator, resamples: int = 10_000, level: float = 0.95
) -> Interval:
    """Mean of ``values`` with the percentile bootstrap interval (Efron 1979).

    ``resamples`` means of ``len(values)`` draws with replacement; the interval holds their
    central ``level`` fraction. One value gives a zero-width interval.

    Raises:
        ValueError: no values, or ``level`` outside (0, 1).
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        raise ValueError("bootstrap_mean_interval needs at least one value.")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}.")
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return Interval(float(x.mean()), float(low), float(high))


class McNemar(NamedTuple):
    """An exact McNemar test on paired binary outcomes of methods A and B.

    Attributes:
        a_only: pairs where only A succeeded; b_only: where only B did.
        both, neither: concordant pairs.
        p_value: two-sided exact p-value, ``min(1, 2 P[Bin(a_only + b_only, 1/2) <= min])``.
    """

    a_only: int
    b_only: int
    both: int
    neither: int
    p_value: float


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> McNemar:
    """Exact McNemar test of paired successes ``a[i]``, ``b[i]`` (the same situation ``i``).

    Only discordant pairs carry information; under the null each is A's with probability 1/2.

    Raises:
        ValueError: sequences of different lengths.
    """
    from scipy.stats import binom

    if len(a) != len(b):
        raise ValueError(f"paired outcomes need equal lengths, got {len(a)} and {len(b)}.")
    pairs = [(bool(x), bool(y)) for x, y in zip(a, b)]
    a_only = sum(x and not y for x, y in pairs)
    b_only = sum(y and not x for x, y in pairs)
    both = sum(x and y for x, y in pairs)
    n = a_only + b_only
    p = 1.0 if n == 0 else min(1.0, 2.0 * float(binom.cdf(min(a_only, b_only), n, 0.5)))
    return McNemar(a_only, b_only, both, len(pairs) - n - both, p)
