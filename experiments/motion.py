"""The protocol's methods: wired from the registry, fitted per segment, J_DTW.

- **Fitting for execution** (:func:`fit_segmented`): the method's full motion through
  ``fwmg.Segmented``, one method per segment (reach frames (start, source), transport frames
  (source, target), withdrawal frames (target, target)); the methods of :data:`WHOLE_DEMO_METHODS` on the whole 3-frame demos.
- **J_DTW** (the paper's metric, ``fwmg.dtw_distance`` on positions) is computed on the
  transport-and-place segment: methods are fitted on the training demos' transport segments
  (:func:`fit_transport`) and generate in a demo's (source, target) frames.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fwmg
from experiments.demos import demo_place_time, load_demonstrations
from experiments.errors import MethodFailedError
from experiments.orientations import held_after
from experiments.segments import (
    demo_segment_frames,
    execution_segment_frames_for,
    segment_frames_for,
    segments,
    transport_segment,
)
from experiments.situations import SimSituationSampler
from experiments.trial_spec import FitSpec
from fwmg import Demonstration, Frame, Trajectory
from fwmg.errors import FwmgError
from fwmg.seeds import spawn_key

PAPER_METHODS = (
    "fwmg",
    "tpgmm-augmented",
    "tpgmm",
    "fixed-f2-0",
    "fixed-f2-1",
    "linear-f2",
    "switch-f2",
)
"""Methods whose success rates ``fwmg paper`` reports: the paper's three and the ablations."""


WHOLE_DEMO_METHODS = ("fwmg-direct",)
"""Methods fitted on the whole 3-frame demos [start, source, target], without segmentation."""

SEEDED_METHODS = ("tpgmm-augmented",)
"""Methods whose fit draws random numbers; they get a seed derived from the run's seed."""

FRAME_COUNT_METHODS = ("tpgmm", "tpgmm-augmented")
"""Methods told how many frames a segment has (``n_frames``), where it is not two."""


def make_method(
    name: str, task: str, seed: int, frame_indices: tuple[int, ...] = (1, 2), **overrides: Any
) -> Any:
    """A fresh, unfitted method from the registry, with the protocol's wiring.

    ``tpgmm-augmented`` gets a :class:`SimSituationSampler` for the segment's frames and a seed
    derived from ``seed``, the task and the segment.
    """
    kwargs = dict(overrides)
    if name in FRAME_COUNT_METHODS and len(frame_indices) != 2 and "n_frames" not in kwargs:
        kwargs["n_frames"] = len(frame_indices)
    if name == "tpgmm-augmented" and "situation_sampler" not in kwargs:
        kwargs["situation_sampler"] = SimSituationSampler(task, frame_indices)
    if name in SEEDED_METHODS and "seed" not in kwargs:
        kwargs["seed"] = int(spawn_key(seed, task, name, *frame_indices).generate_state(1)[0])
    return fwmg.make_method(name, **kwargs)


def segment_factories(
    name: str,
    task: str,
    seed: int,
    params: dict[str, Any],
    n_frames: int = 3,
    withdrawal: bool = True,
) -> list[Callable[[], Any]]:
    """One picklable factory per segment of ``execution_segment_frames_for(n_frames,
    withdrawal)``
    (:data:`experiments.segments.EXECUTION_SEGMENT_FRAMES` for 3 frames) for
    ``fwmg.Segmented``: :func:`make_method` wired for that segment's frames."""
    return [
        functools.partial(make_method, name, task, seed, tuple(frames), **params)
        for frames in execution_segment_frames_for(n_frames, withdrawal)
    ]


def learned_orientation(demos: list[Any]) -> Any:
    """A ``fwmg.LearnedOrientation`` fitted on ``demos``, aligned by the paper's frame-weighted
    position fit of the same demos (default parameters)."""
    position = fwmg.FrameWeightedGenerator(orientation=None).fit(demos)
    return fwmg.LearnedOrientation().fit(demos, position.relevance)


@dataclass
class FittedMotion:
    """A method fitted for execution, with what generating a full plan needs.

    ``place_times``: when each demo's object entered the target (``experiments.demos.
    demo_place_time``), None to read them from ``spec.demos`` on first use (demos given without
    their files get none; :func:`fit_segmented` reads them at the fit in a task that holds the
    entry, so that a motion outlives its demo files).
    """

    spec: FitSpec
    model: Any
    demos: list[Demonstration]
    place_times: list[float | None] | None = None
    _learned: dict[bool, list[Any]] = field(default_factory=dict)
    _segments: dict[bool, list[list[Demonstration]]] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """The frames of the training demos (3, or 4 with an obstacle): a situation's first
        ``n_frames`` frames are what the method sees (demos without the obstacle's frame give
        the methods without it)."""
        return self.demos[0].n_frames

    def holds_entry(self) -> bool:
        """Whether the task's place keeps the hand's orientation from the object's entry into
        the target (``envs.registry.TaskSpec.place_holds_orientation``)."""
        import envs

        return envs.get_task(self.spec.task).place_holds_orientation

    def demo_place_times(self) -> list[float | None]:
        """When each demo's object entered the target (None where it cannot be told)."""
        if self.place_times is None:
            files = self.spec.demos
            self.place_times = (
                [demo_place_time(str(p)) for p in files]
                if len(files) == len(self.demos)
                else [None] * len(self.demos)
            )
        return self.place_times

    def demo_segments(self, held: bool = False) -> list[list[Demonstration]]:
        """Each demo's segments (reach, transport, withdrawal), split on first use; ``held``
        (the shared plan rules, in a task whose place holds the orientation): with each demo's
        orientation from its place event on (:func:`~experiments.orientations.held_after`)."""
        held = held and self.holds_entry()
        if held not in self._segments:
            demos = self.demos
            if held:
                demos = [held_after(d, t) for d, t in zip(demos, self.demo_place_times())]
            self._segments[held] = [segments(d) for d in demos]
        return self._segments[held]

    def learned_orientations(self, held: bool = False) -> list[Any]:
        """One ``fwmg.LearnedOrientation`` per paper segment (reach, transport), fitted on the
        demos' segments (:meth:`demo_segments` with ``held``; aligned by the paper's
        frame-weighted fit of the segment, whatever the method), on first use. (The
        withdrawal, in one frame, has nothing to blend.)"""
        held = held and self.holds_entry()
        if held not in self._learned:
            split = self.demo_segments(held)
            self._learned[held] = [
                learned_orientation([s[k] for s in split]) for k in range(len(split[0]))
            ]
        return self._learned[held]

    def settings(self) -> list[dict[str, Any]]:
        """Each segment method's chosen settings (``fwmg.method_settings``, e.g. TP-GMM's
        tuned regularisation and components), reach first; recorded in every trial row."""
        return [fwmg.method_settings(m) for m in getattr(self.model, "methods", [self.model])]


def fit_segmented(spec: FitSpec) -> FittedMotion:
    """Fit ``spec.method`` per segment on the demo files of ``spec`` (deterministic); the
    methods of :data:`WHOLE_DEMO_METHODS` on the whole 3-frame demos instead.

    Raises:
        MethodFailedError: the method's own ``fit`` raised (the project's errors about inputs
            pass through).
    """
    demos = load_demonstrations(spec.demos)
    n_frames = demos[0].n_frames
    if spec.method in WHOLE_DEMO_METHODS:
        every = tuple(range(n_frames))
        method = make_method(spec.method, spec.task, spec.seed, every, **dict(spec.params))
    else:
        layout = demo_segment_frames(demos)
        factories = segment_factories(
            spec.method, spec.task, spec.seed, dict(spec.params), n_frames, len(layout) > 2
        )
        method = fwmg.Segmented(factories, segment_frames=layout)
    try:
        model = method.fit(demos)
    except FwmgError:
        raise
    except Exception as exc:
        raise MethodFailedError(
            f"fitting {spec.method} on {spec.task} failed: {type(exc).__name__}: {exc}"
        ) from exc
    motion = FittedMotion(spec=spec, model=model, demos=demos)
    if motion.holds_entry():
        motion.demo_place_times()  # read now, while the demo files are there
    return motion


def fit_transport(
    name: str, task: str, demos: Sequence[Demonstration], seed: int, **overrides: Any
) -> Any:
    """``name`` fitted on the transport segments of ``demos`` (the J_DTW protocol)."""
    return fit_segment_model(name, task, [transport_segment(d) for d in demos], seed, **overrides)


def fit_segment_model(
    name: str, task: str, segments: Sequence[Demonstration], seed: int, **overrides: Any
) -> Any:
    """``name`` fitted on transport segments (frames source, target and any further ones)
    already split."""
    frames = segment_frames_for(segments[0].n_frames + 1)[1] if segments else (1, 2)
    return make_method(name, task, seed, tuple(frames), **overrides).fit(list(segments))


def generate_transport(
    model: Any, frames: Sequence[Frame], rng: np.random.Generator, reference: int | None = None
) -> Trajectory:
    """A transport-segment model's trajectory for ``frames``; ``reference`` (a demo index) for
    methods that transform a reference demo (they have ``select_reference``), ignored by the
    others, whose output does not depend on one."""
    if reference is not None and hasattr(model, "select_reference"):
        return model.generate(list(frames), rng=rng, reference=reference)
    return model.generate(list(frames), rng=rng)


def jdtw(X: NDArray[np.float64], Y: NDArray[np.float64]) -> float:
    """The paper's J_DTW between two position sequences (normalised DTW, metres)."""
    return float(fwmg.dtw_distance(X, Y))
