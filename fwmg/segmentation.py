"""Tasks with more than two frames (sect. 2.5): segments at gripper events, joined back.

A demonstration of a pick-and-place task carries the frames ``[start, source, target]`` and a
gripper command that is 0 (open), then 1 (closed) from the grasp, then 0 again from the
release. :func:`split_at_gripper_events` cuts it into two-frame segments: segment 0 (reach,
frames ``(0, 1)``) from the first point up to the close event, segment 1 (transport, frames
``(1, 2)``) from the close event to the open event. The point at an event (the first point
with the new command) belongs to both segments so that they meet; points after the last
event used (the retreat after release) are not learned.

:class:`Segmented` fits one method per segment and generates a continuous motion with the
gripper command per point. It works with any method with ``fit(demos) -> self`` and
``generate(frames, rng=None) -> Trajectory``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fwmg.errors import FwmgError, InvalidDemonstrationError, NotFittedError
from fwmg.frames import Frame
from fwmg.method_protocol import ReferenceMethod
from fwmg.progress import progress_index
from fwmg.trajectory import (
    MIN_PATH_LENGTH,
    Demonstration,
    Trajectory,
    check_same_frame_count,
    gripper_closed,
)

try:
    from typing import Self
except ImportError:  # Python 3.10
    from typing_extensions import Self

DEFAULT_SEGMENT_FRAMES: tuple[tuple[int, int], ...] = ((0, 1), (1, 2))
"""Reach-and-grasp (start, source) and transport-and-place (source, target)."""


class _SegmentMethod(Protocol):
    def fit(self, demos: Sequence[Demonstration]) -> Any: ...

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory: ...


def gripper_events(gripper: NDArray[np.float64]) -> NDArray[np.intp]:
    """Indices ``t`` where the gripper state (closed: ``gripper_closed``) differs from ``t-1``."""
    closed = gripper_closed(gripper)
    return np.flatnonzero(closed[1:] != closed[:-1]) + 1


def _check_segment_frames(
    segment_frames: Sequence[Sequence[int]], n_frames: int | None = None
) -> tuple[tuple[int, ...], ...]:
    pairs = tuple(tuple(int(i) for i in frames) for frames in segment_frames)
    if not pairs:
        raise FwmgError("segment_frames must list at least one (frame 1, frame 2) index pair.")
    for frames in pairs:
        if len(frames) < 2:
            raise FwmgError(
                f"a segment needs at least two frames (its frame 1, frame 2, ...), got {frames}."
            )
        if n_frames is not None and not all(0 <= i < n_frames for i in frames):
            raise InvalidDemonstrationError(
                f"segment frames {frames} are out of range for demos with {n_frames} frames "
                f"(valid indices 0..{n_frames - 1})."
            )
    return pairs


def split_at_gripper_events(
    demo: Demonstration, segment_frames: Sequence[Sequence[int]] = DEFAULT_SEGMENT_FRAMES
) -> list[Demonstration]:
    """Cut a multi-frame demonstration into segments (two frames or more) at its gripper events.

    Segment ``k`` runs from gripper event ``k-1`` (the first point for ``k = 0``) to event
    ``k`` inclusive (the last point when the demo has no event ``k``), with frames
    ``[demo.frames[i] for i in segment_frames[k]]`` (e.g. ``(a_k, b_k)``, or ``(a_k, b_k, c_k)``
    for a segment with a third frame such as an obstacle). Per-point arrays are sliced alike;
    ``metadata`` gains ``"segment": k``.

    Args:
        demo: A demonstration with a gripper command.
        segment_frames: The frame indices of each segment (at least two), in order.

    Returns:
        One Demonstration per segment.

    Raises:
        InvalidDemonstrationError: no gripper, too few gripper events, frame indices out of
            range, or a segment shorter than 2 points or of zero length.
    """
    pairs = _check_segment_frames(segment_frames, demo.n_frames)
    if demo.gripper is None:
        raise InvalidDemonstrationError(
            "splitting at gripper events needs a demonstration with a gripper command (T,)."
        )
    events = gripper_events(demo.gripper)
    if len(events) < len(pairs) - 1:
        raise InvalidDemonstrationError(
            f"{len(pairs)} segments need at least {len(pairs) - 1} gripper events "
            f"(0->1 close, 1->0 open), the demo has {len(events)}."
        )
    last = len(demo) - 1
    bounds = [0, *(int(e) for e in events[: len(pairs)])]
    if len(bounds) == len(pairs):
        bounds.append(last)
    segments = []
    for k, indices in enumerate(pairs):
        start, end = bounds[k], bounds[k + 1]
        window = slice(start, end + 1)
        positions = demo.positions[window]
        length = float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
        if end - start < 1 or length < MIN_PATH_LENGTH:
            raise InvalidDemonstrationError(
                f"segment {k} (points {start}..{end}) has {end - start + 1} points and length "
                f"{length:.3g} m; a segment needs at least 2 points and must move."
            )
        segments.append(
            Demonstration(
                positions=positions,
                frames=[demo.frames[i] for i in indices],
                orientations=None if demo.orientations is None else demo.orientations[window],
                gripper=demo.gripper[window],
                time=None if demo.time is None else demo.time[window],
                metadata={**demo.metadata, "segment": k},
            )
        )
    return segments


def _arc_fraction(positions: NDArray[np.float64]) -> NDArray[np.float64]:
    """The progress index (``fwmg.progress_index``), or the point count's fraction for a
    standing segment (which has none)."""
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    if float(steps.sum()) < MIN_PATH_LENGTH:  # a standing segment: fade over its point count
        return np.linspace(0.0, 1.0, positions.shape[0])
    return progress_index(positions)


class Segmented:
    """One method per segment of a multi-frame task, joined into one continuous motion.

    Args:
        method_factory: Called with no arguments to make a fresh method per segment, with
            ``fit(demos) -> self`` and ``generate(frames, rng=None) -> Trajectory`` (e.g.
            ``fwmg.FrameWeightedGenerator`` or ``fwmg.TPGMM``); or a sequence of such
            factories, one per segment (segment ``k``'s method is ``method_factory[k]()``).
        segment_frames: The frame indices of each segment, two or more (default reach ``(0, 1)`` and
            transport ``(1, 2)``).
        blend_fraction: Joins: each later segment is shifted so it starts where the previous
            one ended, the offset fading out linearly over this fraction of its arc length.

    Attributes:
        methods: The fitted method of each segment.
        gripper_states: The gripper command during each segment and after the last event,
            (n_segments + 1,), from the first training demo.

    The generated Trajectory has the gripper per point as in the demos: segment ``k``'s points
    carry ``gripper_states[k]``, each join point the next segment's state (the grasp is
    commanded on arrival), and the last point the state after the last event (the release).
    Orientations are concatenated when every segment has them; time continues across joins
    when every segment has it.
    """

    def __init__(
        self,
        method_factory: Callable[[], _SegmentMethod] | Sequence[Callable[[], _SegmentMethod]],
        segment_frames: Sequence[Sequence[int]] = DEFAULT_SEGMENT_FRAMES,
        blend_fraction: float = 0.25,
    ) -> None:
        if not 0.0 <= blend_fraction <= 1.0:
            raise FwmgError(f"blend_fraction must be in [0, 1], got {blend_fraction!r}.")
        self.segment_frames = _check_segment_frames(segment_frames)
        if callable(method_factory):
            factories = [method_factory] * len(self.segment_frames)
        else:
            factories = list(method_factory)
            if len(factories) != len(self.segment_frames):
                raise FwmgError(
                    f"method_factory has {len(factories)} factories for "
                    f"{len(self.segment_frames)} segments; give one per segment or one callable."
                )
        self.method_factories: list[Callable[[], _SegmentMethod]] = factories
        self.blend_fraction = float(blend_fraction)
        self.methods: list[_SegmentMethod] = []
        self.gripper_states: NDArray[np.float64] | None = None
        self.n_frames: int | None = None

    def fit(self, demos: Sequence[Demonstration]) -> Self:
        """Split every demo and fit one fresh method per segment on its segments."""
        if not demos:
            raise InvalidDemonstrationError("Segmented.fit needs at least one demonstration.")
        n_frames = check_same_frame_count(demos)
        _check_segment_frames(self.segment_frames, n_frames)
        splits = [split_at_gripper_events(d, self.segment_frames) for d in demos]
        methods = []
        for k in range(len(self.segment_frames)):
            method = self.method_factories[k]()
            method.fit([segments[k] for segments in splits])
            methods.append(method)
        first = splits[0]
        states = [float(first[0].gripper[0])]  # type: ignore[index]
        states += [float(seg.gripper[-1]) for seg in first]  # type: ignore[index]
        self.methods = methods
        self.gripper_states = np.asarray(states)
        self.n_frames = n_frames
        return self

    def reference_candidates(
        self, frames: Sequence[Frame], segments: int | None = None
    ) -> list[tuple[int, ...]]:
        """Every choice of one reference demo per segment, best first.

        ``segments``: choose for the first ``segments`` segments only (tuples of that length;
        None: every segment).

        The first is what :meth:`generate` picks by itself (each segment method's
        ``select_reference``, e.g. the nearest demo under
        :attr:`fwmg.FrameWeightedGenerator.reference` ``"nearest"``); the others follow by the
        sum of the segments' reference distances (``reference_distances``), ties by index.
        Empty when a segment's method has no references (not a :class:`fwmg.ReferenceMethod`,
        e.g. TP-GMM).
        """
        frames = self._check_frames(frames)
        distances, chosen = [], []
        n = len(self.methods) if segments is None else segments
        for method, indices in zip(self.methods[:n], self.segment_frames[:n]):
            if not isinstance(method, ReferenceMethod):
                return []
            own = [frames[i] for i in indices]
            distances.append(np.asarray(method.reference_distances(own), dtype=np.float64))
            chosen.append(int(method.select_reference(own)))
        nearest = tuple(chosen)
        others = sorted(
            (c for c in itertools.product(*(range(len(d)) for d in distances)) if c != nearest),
            key=lambda c: (sum(float(d[r]) for d, r in zip(distances, c)), c),
        )
        return [nearest, *others]

    def _check_frames(self, frames: Sequence[Frame]) -> list[Frame]:
        if not self.methods or self.n_frames is None:
            raise NotFittedError("Segmented.generate needs fit(demos) first.")
        frames = list(frames)
        if len(frames) != self.n_frames:
            raise InvalidDemonstrationError(
                f"this model was fitted on demos with {self.n_frames} frames; got {len(frames)}."
            )
        return frames

    def _check_references(self, references: Sequence[int | None] | None) -> list[dict[str, int]]:
        n = len(self.methods)
        if references is None:
            return [{} for _ in range(n)]
        references = list(references)
        if len(references) != n:
            raise FwmgError(
                f"references must give one demo index (or None) per segment: {n} segments, "
                f"got {len(references)}."
            )
        kwargs: list[dict[str, int]] = []
        for k, (method, r) in enumerate(zip(self.methods, references)):
            if r is None:
                kwargs.append({})
                continue
            if not isinstance(method, ReferenceMethod):
                raise FwmgError(
                    f"segment {k}'s method ({type(method).__name__}) has no reference demos; "
                    "give None for it."
                )
            kwargs.append({"reference": r})
        return kwargs

    def generate_segments(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        references: Sequence[int | None] | None = None,
    ) -> list[Trajectory]:
        """Each segment's motion in the new situation, not joined (see :meth:`generate`)."""
        frames = self._check_frames(frames)
        kwargs = self._check_references(references)
        return [
            method.generate([frames[i] for i in indices], rng=rng, **kw)
            for method, indices, kw in zip(self.methods, self.segment_frames, kwargs)
        ]

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        references: Sequence[int | None] | None = None,
    ) -> Trajectory:
        """The joined motion for the situation ``frames`` (all the task's frames).

        Args:
            frames: The new situation, all the task's frames.
            rng: Passed to each segment's method.
            references: Optional reference demo index per segment (None entries: the method
                chooses), e.g. one of :meth:`reference_candidates`; only for methods of the
                :class:`fwmg.ReferenceMethod` protocol (None for the others).
        """
        parts = self.generate_segments(frames, rng, references)
        assert self.gripper_states is not None
        positions = [parts[0].positions]
        gripper = [np.full(len(parts[0]), self.gripper_states[0])]
        for k, part in enumerate(parts[1:], start=1):
            offset = positions[-1][-1] - part.positions[0]
            fade = np.zeros(len(part))
            if self.blend_fraction > 0:
                fade = np.clip(1.0 - _arc_fraction(part.positions) / self.blend_fraction, 0.0, 1.0)
            fade[0] = 1.0
            positions.append((part.positions + fade[:, None] * offset)[1:])
            gripper[-1][-1] = self.gripper_states[k]
            gripper.append(np.full(len(part) - 1, self.gripper_states[k]))
        gripper[-1][-1] = self.gripper_states[-1]
        orientations = None
        if all(p.orientations is not None for p in parts):
            orientations = np.concatenate(
                [parts[0].orientations, *(p.orientations[1:] for p in parts[1:])]  # type: ignore[index]
            )
        time: NDArray[np.float64] | None = None
        if all(p.time is not None for p in parts):
            times = [parts[0].time]
            for part in parts[1:]:
                assert part.time is not None and times[-1] is not None
                times.append((part.time - part.time[0] + times[-1][-1])[1:])
            time = np.concatenate(times)  # type: ignore[arg-type]
        return Trajectory(
            positions=np.concatenate(positions),
            orientations=orientations,
            gripper=np.concatenate(gripper),
            time=time,
        )
