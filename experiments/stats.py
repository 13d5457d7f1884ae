"""Statistics of trial outcomes: success rates with Wilson score intervals."""

from __future__ import annotations

import math
from typing import NamedTuple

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
