"""A method of a researcher's own, outside fwmg: the test plug-in of ``tests/test_plugins.py``.

Put ``tests/plugins`` on the path (``PYTHONPATH``) and use ``--method
fwmg_replay_plugin:Replay``, or add its entry point (``replay``) to run it by name.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

import fwmg

__version__ = "0.1.0"


class Replay:
    """Rigid replay of the first demo with one task frame (``frame``: 0 or 1)."""

    def __init__(self, frame: int = 0) -> None:
        if frame not in (0, 1):
            raise ValueError(f"frame must be 0 or 1, got {frame!r}.")
        self.frame = frame

    def fit(self, demos: Sequence[fwmg.Demonstration]) -> Replay:
        self.demo = demos[0]
        return self

    def generate(
        self, frames: Sequence[fwmg.Frame], rng: np.random.Generator | None = None
    ) -> fwmg.Trajectory:
        local = self.demo.frames[self.frame].to_local(self.demo.positions)
        return fwmg.Trajectory(positions=frames[self.frame].to_world(local))


class NoFit:
    """Not a method: it cannot learn."""

    def generate(self, frames: Sequence[fwmg.Frame], rng: object = None) -> None:
        return None


class BrokenFit:
    """A method with a bug: its fit raises."""

    def fit(self, demos: Sequence[fwmg.Demonstration]) -> BrokenFit:
        raise RuntimeError(f"BrokenFit cannot learn from {len(demos)} demos")

    def generate(
        self, frames: Sequence[fwmg.Frame], rng: np.random.Generator | None = None
    ) -> fwmg.Trajectory:
        raise AssertionError("never fitted")
