"""Statistics against brute-force references: bootstrap interval, exact McNemar test."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from experiments.stats import bootstrap_mean_interval, mcnemar_exact


def test_mcnemar_p_value_is_the_exact_two_sided_binomial_tail() -> None:
    a = [True] * 9 + [False] * 2 + [True] * 5 + [False] * 4
    b = [False] * 9 + [True] * 2 + [True] * 5 + [False] * 4
    test = mcnemar_exact(a, b)
    assert (test.a_only, test.b_only, test.both, test.neither) == (9, 2, 5, 4)
    n = 11
    tail = sum(math.comb(n, k) for k in range(0, 3)) / 2**n
    assert test.p_value == pytest.approx(2 * tail, rel=1e-12)


def test_mcnemar_is_symmetric_and_one_without_discordant_pairs() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.random(40) < 0.6, rng.random(40) < 0.4
    assert mcnemar_exact(a, b).p_value == pytest.approx(mcnemar_exact(b, a).p_value)
    assert mcnemar_exact(a, a).p_value == 1.0
    with pytest.raises(ValueError, match="equal lengths"):
        mcnemar_exact([True], [True, False])


def test_mcnemar_p_value_is_the_permutation_test_over_discordant_pairs() -> None:
    """Brute force: flip every discordant pair's owner; the share of outcomes as extreme."""
    a_only, b_only = 5, 1
    n = a_only + b_only
    extreme = min(a_only, b_only)
    counts = [sum(bits) for bits in itertools.product((0, 1), repeat=n)]
    p = sum(min(c, n - c) <= extreme for c in counts) / len(counts)
    test = mcnemar_exact([True] * a_only + [False] * b_only, [False] * a_only + [True] * b_only)
    assert test.p_value == pytest.approx(p)


def test_bootstrap_interval_contains_the_mean_and_is_seeded() -> None:
    values = np.random.default_rng(1).normal(0.05, 0.01, 10)
    a = bootstrap_mean_interval(values, np.random.default_rng(2))
    b = bootstrap_mean_interval(values, np.random.default_rng(2))
    assert a == b and a.low < a.rate < a.high
    assert a.rate == pytest.approx(values.mean())
    # The percentile interval of the mean shrinks like 1/sqrt(n): about +-1.96 s/sqrt(n).
    assert a.high - a.low == pytest.approx(2 * 1.96 * values.std() / np.sqrt(10), rel=0.25)
    one = bootstrap_mean_interval([0.3], np.random.default_rng(0))
    assert one.low == one.rate == one.high == 0.3
    with pytest.raises(ValueError, match="at least one value"):
        bootstrap_mean_interval([], np.random.default_rng(0))
