"""Which demos train in the paper's studies: training pairs like the protocol's (two demos by one
person, their frame-2 offsets :data:`PAIR_DISTANCE` apart) and subsets of a demo pool."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fwmg.trajectory import Demonstration

PAIR_DISTANCE = 0.18
"""The paper's real training pair: frame 2 seen from frame 1 differs by 0.18 m. Table 1's
training pairs are the pool pairs nearest this distance (``envs.sampling``'s protocol pair is
drawn 0.15-0.21 m apart)."""


def frame2_offset(demo: Demonstration) -> NDArray[np.float64]:
    """(3,) frame 2's origin seen from frame 1 in a two-frame (transport) demo, m."""
    f1, f2 = demo.frames
    return np.asarray(f1.A.T @ (f2.b - f1.b))


def training_pairs(
    demos: Sequence[Demonstration], count: int, distance: float = PAIR_DISTANCE
) -> list[tuple[int, int]]:
    """The ``count`` pairs of ``demos`` (transport segments) whose frame-2 offsets
    (:func:`frame2_offset`) differ by nearest ``distance``, nearest first (ties by index): pairs
    like the protocol's, two demonstrations by one person."""
    offsets = [frame2_offset(d) for d in demos]
    pairs = list(itertools.combinations(range(len(demos)), 2))
    gap = {p: abs(float(np.linalg.norm(offsets[p[0]] - offsets[p[1]])) - distance) for p in pairs}
    return sorted(pairs, key=lambda p: (gap[p], p))[:count]


def combinations_from_pool(
    pool_size: int, n: int, count: int, rng: np.random.Generator
) -> list[tuple[int, ...]]:
    """``count`` distinct ``n``-subsets of ``range(pool_size)`` (all of them if fewer exist)."""
    total = math.comb(pool_size, n)
    if total <= count:
        return list(itertools.combinations(range(pool_size), n))
    chosen: set[tuple[int, ...]] = set()
    while len(chosen) < count:
        chosen.add(tuple(sorted(int(i) for i in rng.choice(pool_size, size=n, replace=False))))
    return sorted(chosen)
