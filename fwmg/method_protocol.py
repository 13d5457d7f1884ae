"""What a motion-generation method is: the :class:`Method` protocol, the :class:`ReferenceMethod`
protocol of methods that transform one of their demos, the check of the demonstrations a method
is fitted on, and the settings a fitted method reports."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from fwmg.errors import FitError, InvalidDemonstrationError
from fwmg.frames import Frame
from fwmg.trajectory import Demonstration, Trajectory, check_same_frame_count

if TYPE_CHECKING:
    from typing_extensions import Self


@runtime_checkable
class Method(Protocol):
    """A motion-generation method: learn from demonstrations, generate for new frames."""

    def fit(self, demos: Sequence[Demonstration]) -> Self:
        """Learn from ``demos`` (each with the task frames of its situation); return self."""
        ...

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        """The motion for the situation ``frames`` (frame 1 start, frame 2 end)."""
        ...


@runtime_checkable
class ReferenceMethod(Protocol):
    """A method that transforms one of its training demos (the frame-weighted family): the
    candidate references can be ranked, and ``generate`` takes the one to use.

    :class:`fwmg.Segmented` passes a per-segment reference only to methods of this protocol.
    """

    def fit(self, demos: Sequence[Demonstration]) -> Self: ...

    def reference_distances(self, frames: Sequence[Frame]) -> np.ndarray:
        """A distance (M,) from ``frames`` to each training demo's situation (nearer first)."""
        ...

    def select_reference(self, frames: Sequence[Frame]) -> int:
        """The index of the demo ``generate`` uses by default for ``frames``."""
        ...

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        reference: int | None = None,
    ) -> Trajectory:
        """The motion for ``frames`` from demo ``reference`` (None: :meth:`select_reference`)."""
        ...


def check_demonstrations(
    demos: Sequence[Any], method: str, n_frames: int | None = None
) -> list[Demonstration]:
    """``demos`` as a list, after checking they are Demonstrations (with ``n_frames`` frames).

    Args:
        demos: what was passed to ``fit``.
        method: the method's name, for the messages.
        n_frames: the exact number of frames required, or None for any (>= 2).

    Raises:
        FitError: no demonstrations.
        InvalidDemonstrationError: an item is not a Demonstration (e.g. a Trajectory, which has
            no task frames) or has another number of frames.
    """
    demos = list(demos)
    if not demos:
        raise FitError(f"{method} needs at least one demonstration, got none.")
    for i, demo in enumerate(demos):
        if not isinstance(demo, Demonstration):
            raise InvalidDemonstrationError(
                f"demos[{i}] is a {type(demo).__name__} without task frames; {method} needs "
                "fwmg.Demonstration objects (e.g. Trajectory.to_demonstration(frames))."
            )
    counts = [d.n_frames for d in demos]
    if n_frames is not None and any(c != n_frames for c in counts):
        raise InvalidDemonstrationError(
            f"{method} was built for n_frames={n_frames} task frames, but the demonstrations "
            f"have {counts}; pass demos with exactly {n_frames} frames (split multi-frame demos "
            "into segments, e.g. with fwmg.Segmented) or set n_frames."
        )
    return demos


def method_settings(model: Any) -> dict[str, Any]:
    """JSON-safe settings a fitted method chose or was given, for result rows.

    ``model.settings()`` when the method has it (TP-GMM: the chosen ``n_components``, ``reg``
    and how they were set), else ``{}``.
    """
    settings = getattr(model, "settings", None)
    return dict(settings()) if callable(settings) else {}


def check_frame_weighted_demos(demos: Sequence[Demonstration], minimum: int = 2) -> int:
    """The common number of frames ``K >= 2`` of at least ``minimum`` Demonstrations.

    Raises:
        FitError: fewer than ``minimum`` demos.
        InvalidDemonstrationError: not Demonstrations, different frame counts, or fewer
            than 2 frames.
    """
    if len(demos) < minimum:
        raise FitError(
            f"fitting needs at least {minimum} demonstrations (one ordered pair), got {len(demos)}."
        )
    for i, demo in enumerate(demos):
        if not isinstance(demo, Demonstration):
            raise InvalidDemonstrationError(
                f"demos[{i}] is {type(demo).__name__}; expected fwmg.Demonstration."
            )
    n_frames = check_same_frame_count(demos)
    if n_frames < 2:
        raise InvalidDemonstrationError(
            f"frame-weighted fitting needs demonstrations with at least 2 frames (frame 1 the "
            f"base, then the others), got {n_frames}."
        )
    return n_frames


def check_two_frame_demos(demos: Sequence[Demonstration], minimum: int = 2) -> None:
    """Raise unless ``demos`` are at least ``minimum`` Demonstrations with exactly 2 frames."""
    n_frames = check_frame_weighted_demos(demos, minimum)
    if n_frames != 2:
        raise InvalidDemonstrationError(
            f"this method needs demonstrations with exactly 2 frames, got {n_frames}; "
            "split multi-frame demos into segments first (fwmg.split_at_gripper_events)."
        )
