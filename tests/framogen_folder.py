"""A small folder in the layout of the authors' FraMoGen repository, built from synthetic demos.

Each synthetic demo is moved rigidly so that its frame 1 is the authors' fixed source vase;
its frame 2 becomes the target vase held by the left hand, written as the hand's pose in the
left base frame through a known ``left_to_right`` transform. Standstill samples (repeated
and 1 mm steps) are added after the first sample, for the 4 mm rule to drop.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from fwmg import Demonstration, Frame, make_synthetic_demos
from fwmg.framogen import (
    DEMO_FOLDER,
    FLOWER_FOLDER,
    TRANSFORM_FILE,
    source_vase_frame,
    vase_in_hand,
)

N_DEMOS = 14
N_STANDSTILL = 6
"""Samples added after the first one of each demo: 3 repeats and 3 steps of 1 mm."""


def left_to_right() -> Frame:
    """A known left base -> right base transform (about the real offset, turned slightly)."""
    return Frame(
        Rotation.from_euler("zyx", [3.0, -2.0, 1.0], degrees=True).as_matrix(), [0.06, 1.34, -0.05]
    )


def expected_demos(seed: int = 0) -> list[Demonstration]:
    """The synthetic demos moved so that frame 1 is the source vase (what the loader recovers)."""
    out = []
    for demo in make_synthetic_demos(N_DEMOS, np.random.default_rng(seed), n_points=60):
        to_vase = source_vase_frame().compose(demo.frames[0].inverse())
        out.append(
            Demonstration(
                positions=to_vase.to_world(demo.positions),
                frames=[source_vase_frame(), to_vase.compose(demo.frames[1])],
            )
        )
    return out


def write_folder(root: Path, seed: int = 0) -> list[Demonstration]:
    """Write the clone layout under ``root``; return the demos the loader should recover."""
    demos = expected_demos(seed)
    folder = root / FLOWER_FOLDER / DEMO_FOLDER
    folder.mkdir(parents=True)
    T = left_to_right()
    np.save(root / FLOWER_FOLDER / TRANSFORM_FILE, T.as_matrix())
    for k, demo in enumerate(demos, start=1):
        vase = demo.frames[1]
        # vase = T ∘ hand ∘ vase_in_hand, so hand = T^-1 ∘ vase ∘ vase_in_hand^-1
        hand = T.inverse().compose(vase).compose(vase_in_hand().inverse())
        first = demo.positions[0]
        standstill = [first, first, first] + [
            first + np.array([0.001 * j, 0.0, 0.0]) for j in (1, 2, 3)
        ]
        right = np.vstack([first, *standstill, demo.positions[1:]])  # (T, 3)
        n = len(right)
        quat = Rotation.from_matrix(hand.A).as_quat()  # xyzw
        data = np.vstack([np.tile(hand.b, (n, 1)).T, np.tile(quat, (n, 1)).T, right.T])
        np.save(folder / f"static_{k}.npy", data)
    return demos
