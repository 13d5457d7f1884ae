"""Independent random streams from one seed and names: :func:`spawn_key`.

Every random choice of the project draws from ``numpy.random.default_rng(spawn_key(seed,
*names))``: the situations of an evaluation (``envs.sampling.sampled_rng``), each trial's draws
and each fit's (``experiments.trial_spec``). Names hash stably (CRC-32), so a stream does not
depend on the order in which the others are drawn, nor on the Python process.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np


def spawn_key(seed: int, *names: Any) -> np.random.SeedSequence:
    """A seed sequence from ``seed`` and stable hashes of ``names`` (independent streams)."""
    words = [int(seed) & 0xFFFFFFFF]
    for n in names:
        words.append(zlib.crc32(str(n).encode()) if not isinstance(n, int) else int(n) & 0xFFFFFFFF)
    return np.random.SeedSequence(words)
