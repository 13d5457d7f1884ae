"""Test data shared by the baseline tests: three-frame pick-and-place demonstrations."""

from __future__ import annotations

import numpy as np

from fwmg import Demonstration, Frame
from fwmg.synthetic import make_synthetic_demos


def pick_place_demos(rng: np.random.Generator, n: int) -> tuple[list[Demonstration], list[Frame]]:
    """``n`` demos with frames [start, source, target] and one more situation's frames.

    A straight reach (gripper open) from a start frame to the synthetic transport's first
    point, then the synthetic transport (closed), released at its last point.
    """
    transports = make_synthetic_demos(n + 1, rng, n_points=50)
    demos = []
    for transport in transports:
        start = Frame(np.eye(3), transport.positions[0] + np.r_[rng.uniform(-0.1, 0.1, 2), 0.3])
        reach = np.linspace(start.b, transport.positions[0], 30)
        positions = np.concatenate([reach[:-1], transport.positions])
        gripper = np.r_[np.zeros(len(reach) - 1), np.ones(len(transport) - 1), 0.0]
        demos.append(Demonstration(positions, [start, *transport.frames], gripper=gripper))
    return demos[:n], list(demos[n].frames)
