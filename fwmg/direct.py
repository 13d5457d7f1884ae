"""``fwmg-direct``: one frame-weighted model for the whole demonstration, without segmentation.

The paper splits a pick-and-place demo at its gripper events into two-frame segments
(:class:`fwmg.Segmented`). With K frames in one model (:mod:`fwmg.transform`) the whole demo,
reach and transport, is fitted at once with its three frames (start, source, target): the
relevances decide where each frame governs. The gripper commands are the reference demo's:
generated point ``t`` is the reference's point ``t`` moved, at the same progress ``d_t``, so the
reference's events map through the progress index onto the same samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from fwmg.frames import Frame
from fwmg.generator import FrameWeightedGenerator
from fwmg.orientation import OrientationMode
from fwmg.trajectory import Trajectory


class DirectGenerator(FrameWeightedGenerator):
    """A :class:`fwmg.FrameWeightedGenerator` on whole K-frame demos, with the candidate
    interface of :class:`fwmg.Segmented` (one "segment": the whole demo).

    Args:
        orientation: Default orientation rule (``"frame-weighted"``: the K-frame blend of the
            frames' rigid predictions with the position relevances).
        **kwargs: :class:`fwmg.FrameWeightedGenerator` parameters.
    """

    def __init__(self, orientation: OrientationMode | None = "frame-weighted", **kwargs: Any):
        super().__init__(orientation=orientation, **kwargs)

    def reference_candidates(self, frames: Sequence[Frame]) -> list[tuple[int]]:
        """The reference demos in the :attr:`reference` rule's order, as 1-tuples."""
        return [(i,) for i in self.reference_order(frames)]

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        *,
        reference: int | None = None,
        references: Sequence[int] | None = None,
        orientation: OrientationMode | Literal["default"] | None = "default",
    ) -> Trajectory:
        """:meth:`fwmg.FrameWeightedGenerator.generate`; ``references`` (one index, as
        :meth:`reference_candidates` gives) is another way to pass ``reference``."""
        if references is not None:
            reference = int(references[0])
        return super().generate(frames, rng, reference=reference, orientation=orientation)
