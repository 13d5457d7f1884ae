"""The paper's protocol, glued from the streams: demos, fits, generated plans, trials.

Per task: 2 training demos, 4 validation demos (their situations are trials with ground truth)
and a pool of demos for the "error vs number of demos" study, all recorded by the scripted
expert and cached under ``<out>/demos/<task>/<set>/``.

- **J_DTW** (the paper's metric, ``fwmg.dtw_distance`` on positions) is computed on the
  transport-and-place segment: methods are fitted on the training demos' transport segments
  (frames source, target) and generate in a demo's (source, target) frames.
- **Execution**: the plan for a situation is the method's full motion through
  ``fwmg.Segmented`` (reach segment frames (start, source), transport segment frames (source,
  target)); the gripper comes from the segments; methods that give positions only get
  orientations by the paper's slerp rule from the reference demo. ``envs`` turns it into a
  ``Plan`` and runs the trial.

Every function here that touches MuJoCo imports ``envs`` lazily, so that the pipeline's core
(runner, results, tables, plots) imports without it.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fwmg
from experiments.plan_options import DEFAULT_ORIENTATION, ORIENTATION_RULES, PlanOptions
from experiments.results import Row
from experiments.revision import code_revision
from experiments.runner import FitSpec, TrialSpec, spawn_key
from fwmg import Demonstration, Frame, Trajectory

SEGMENT_FRAMES: list[tuple[int, int]] = [(0, 1), (1, 2)]
"""Frames of the segments: reach-and-grasp (start, source), transport-and-place (source, target)."""

TRANSPORT = 1
"""Index of the transport-and-place segment (the paper's J_DTW is computed on it)."""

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

SITUATION_SETS = ("random20", "validation", "train")
"""Named situation sets; an integer N means N situations sampled from the seed."""

DEMO_SETS = ("train", "validation", "pool")


# --------------------------------------------------------------------------- demos


@dataclass(frozen=True)
class ProtocolDemos:
    """Demo file paths of one task, per set, in set order."""

    task: str
    train: tuple[str, ...]
    validation: tuple[str, ...]
    pool: tuple[str, ...] = ()


def dataset_files(directory: str | Path) -> list[str]:
    """Paths of the demos a dataset directory's ``index.json`` lists, in order."""
    from fwmg.demo_file import read_index

    directory = Path(directory)
    return [str(directory / e["file"]) for e in read_index(directory)["demos"]]


def record_protocol_demos(
    task: str,
    demo_root: str | Path,
    seed: int,
    *,
    sets: Sequence[str] = DEMO_SETS,
    pool_size: int | None = None,
    jobs: int = 1,
    executor: Any = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> ProtocolDemos:
    """Record (or reuse the cached) expert demos of ``task`` under ``demo_root/<task>/<set>``.

    With an executor, the sets are recorded concurrently (each set's demos are submitted to
    it from its own thread), so the workers never wait for a set to finish.

    Args:
        pool_size: record only the first ``pool_size`` pool demos (None: the whole pool).
    """

    def one(set_name: str) -> tuple[str, ...]:
        return record_demo_set(
            task,
            set_name,
            demo_root,
            seed,
            pool_size=pool_size,
            jobs=jobs,
            executor=executor,
            progress=progress,
        )

    if executor is not None and len(sets) > 1:
        with ThreadPoolExecutor(max_workers=len(sets)) as threads:
            files = dict(zip(sets, threads.map(one, sets)))
    else:
        files = {s: one(s) for s in sets}
    return ProtocolDemos(
        task=task,
        train=files.get("train", ()),
        validation=files.get("validation", ()),
        pool=files.get("pool", ()),
    )


def record_demo_set(
    task: str,
    set_name: str,
    demo_root: str | Path,
    seed: int,
    *,
    pool_size: int | None = None,
    jobs: int = 1,
    executor: Any = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[str, ...]:
    """Record (or reuse) one demo set of ``task``; return its files in set order."""
    from envs.recording import record_dataset

    out = Path(demo_root) / task / (set_name if seed == 0 else f"{set_name}-seed{seed}")
    limit = pool_size if set_name == "pool" else None
    if limit is not None:
        # The pool is recorded in set order; only the missing head is recorded.
        have = len(dataset_files(out)) if (out / "index.json").exists() else 0
        limit = max(0, limit - have)
    try:
        record_dataset(
            task,
            set_name,
            out,
            seed,
            jobs=jobs,
            executor=executor,
            limit=limit,
            progress=None
            if progress is None
            else functools.partial(progress, f"{task} {set_name}"),
        )
    except Exception as exc:
        if set_name != "pool" and type(exc).__name__ != "ExpertFailedError":
            raise
        if set_name != "pool":
            from experiments.errors import UsageError

            raise UsageError(
                f"cannot record the {task} {set_name} demos: {exc}. Record or teleoperate them "
                f"(`fwmg record` / `fwmg teleop`) and pass the folder with --demos."
            ) from None
        # The pool only feeds Fig. 7a: go on with the demos the expert managed to record.
        print(
            f"warning: {task} pool: {type(exc).__name__}: {exc}; using the demos recorded so far",
            file=sys.stderr,
        )
    if set_name == "pool" and not (out / "index.json").exists():
        return ()  # the expert recorded no pool demo at all; Fig. 7a goes without
    paths = dataset_files(out)
    if set_name == "pool" and pool_size is not None:
        paths = paths[:pool_size]
    return tuple(paths)


MIN_POINT_DISTANCE = 0.004
"""Metres; points closer than this to the previous kept one are dropped before learning and
before J_DTW (the authors' preprocessing, ``fwmg.drop_close_points``). Recordings at the
control rate have ~1600 points per segment, mostly standstill; DTW costs grow with the square
of the length."""


@functools.lru_cache(maxsize=256)
def load_demonstration(path: str) -> Demonstration:
    """The 3-frame demonstration [start, source, target] of a demo file, preprocessed with
    ``fwmg.drop_close_points(MIN_POINT_DISTANCE)`` (first, last and gripper-event points kept)."""
    from fwmg.preprocess import drop_close_points

    return drop_close_points(fwmg.load_demo(path).to_demonstration(), MIN_POINT_DISTANCE)


def load_demonstrations(paths: Sequence[str]) -> list[Demonstration]:
    return [load_demonstration(str(p)) for p in paths]


def segments(demo: Demonstration) -> list[Demonstration]:
    """The reach and transport segments of a 3-frame demo (split at its gripper events)."""
    return list(fwmg.split_at_gripper_events(demo, SEGMENT_FRAMES))


def transport_segment(demo: Demonstration) -> Demonstration:
    """The transport-and-place segment (frames source, target) of a 3-frame demo."""
    return segments(demo)[TRANSPORT]


# --------------------------------------------------------------------------- situations


def situation_from_dict(params: dict[str, Any]) -> Any:
    import envs

    return envs.Situation.from_dict(params)


def _start_frame(task: str, situation: Any) -> Frame:
    import envs

    env = envs.make(task, situation)
    pos, quat = env.tcp_pose()
    return Frame.from_pose(pos, quat)


def situation_frames(task: str, situation: Any) -> list[Frame]:
    """[start (TCP at t=0), source (frame 1), target (frame 2)] of a situation.

    The right arm starts at the same home pose in every situation, so the start frame is
    computed once per task (from a built scene); source and target come from the situation's
    numbers (``envs.task_env.situation_frames``), which is what the scene is built from.
    """
    import envs
    from envs.task_env import situation_frames as container_frames

    start = _first_start_frame(task, situation)
    source, target = container_frames(envs.get_task(task), situation)
    return [start, source, target]


_START_FRAMES: dict[str, Frame] = {}


def _first_start_frame(task: str, situation: Any) -> Frame:
    if task not in _START_FRAMES:
        _START_FRAMES[task] = _start_frame(task, situation)
    return _START_FRAMES[task]


def situations_of(task: str, which: str | int, seed: int) -> list[Any]:
    """The situations of a named set, or ``which`` situations sampled from ``seed``."""
    import envs

    if isinstance(which, int):
        return list(
            envs.sample_situations(
                task, which, np.random.default_rng(spawn_key(seed, task, "situations"))
            )
        )
    return list(envs.situation_set(task, which))


@dataclass(frozen=True)
class SimSituationSampler:
    """``situation_sampler`` for augmented TP-GMM: frames of simulator-sampled situations.

    Draws a situation with ``envs.sample_situations`` (reachable, collision-free, seeded by the
    generator passed in) and returns the frames ``frame_indices`` of [start, source, target].
    """

    task: str
    frame_indices: tuple[int, ...] = (1, 2)

    def __call__(self, rng: np.random.Generator) -> list[Frame]:
        import envs

        situation = envs.sample_situations(self.task, 1, rng)[0]
        frames = situation_frames(self.task, situation)
        return [frames[i] for i in self.frame_indices]


# --------------------------------------------------------------------------- methods


WHOLE_DEMO_METHODS = ("fwmg-direct",)
"""Methods fitted on the whole 3-frame demos [start, source, target], without segmentation."""

SEEDED_METHODS = ("tpgmm-augmented",)
"""Methods whose fit draws random numbers; they get a seed derived from the run's seed."""


def make_method(
    name: str, task: str, seed: int, frame_indices: tuple[int, ...] = (1, 2), **overrides: Any
) -> Any:
    """A fresh, unfitted method from the registry, with the protocol's wiring.

    ``tpgmm-augmented`` gets a :class:`SimSituationSampler` for the segment's frames and a seed
    derived from ``seed``, the task and the segment.
    """
    kwargs = dict(overrides)
    if name == "tpgmm-augmented" and "situation_sampler" not in kwargs:
        kwargs["situation_sampler"] = SimSituationSampler(task, frame_indices)
    if name in SEEDED_METHODS and "seed" not in kwargs:
        kwargs["seed"] = int(spawn_key(seed, task, name, *frame_indices).generate_state(1)[0])
    return fwmg.make_method(name, **kwargs)


class _SegmentFactory:
    """Picklable factory of one method per segment for ``fwmg.Segmented``."""

    def __init__(self, name: str, task: str, seed: int, params: dict[str, Any]):
        self.name, self.task, self.seed, self.params = name, task, seed, params
        self._calls = 0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        # Segmented asks for one method per segment, in segment order.
        segment = kwargs.get("segment", args[0] if args else self._calls)
        self._calls += 1
        frames = SEGMENT_FRAMES[int(segment) % len(SEGMENT_FRAMES)]
        return make_method(self.name, self.task, self.seed, tuple(frames), **self.params)


@dataclass
class FittedMotion:
    """A method fitted for execution, with what generating a full plan needs."""

    spec: FitSpec
    model: Any
    demos: list[Demonstration]
    _learned: list[Any] | None = None

    def learned_orientations(self) -> list[Any]:
        """One ``fwmg.LearnedOrientation`` per segment, fitted on the demos' segments (aligned
        by the paper's frame-weighted fit of the segment, whatever the method), on first use."""
        if self._learned is None:
            split = [segments(d) for d in self.demos]
            self._learned = [
                fwmg.LearnedOrientation().fit([s[k] for s in split])
                for k in range(len(SEGMENT_FRAMES))
            ]
        return self._learned

    def settings(self) -> list[dict[str, Any]]:
        """Each segment method's chosen settings (``fwmg.method_settings``, e.g. TP-GMM's
        tuned regularisation and components), reach first; recorded in every trial row."""
        return [fwmg.method_settings(m) for m in getattr(self.model, "methods", [self.model])]


def fit_segmented(spec: FitSpec) -> FittedMotion:
    """Fit ``spec.method`` per segment on the demo files of ``spec`` (deterministic); the
    methods of :data:`WHOLE_DEMO_METHODS` on the whole 3-frame demos instead."""
    demos = load_demonstrations(spec.demos)
    if spec.method in WHOLE_DEMO_METHODS:
        method = make_method(spec.method, spec.task, spec.seed, (0, 1, 2), **dict(spec.params))
        return FittedMotion(spec=spec, model=method.fit(demos), demos=demos)
    factory = _SegmentFactory(spec.method, spec.task, spec.seed, dict(spec.params))
    model = fwmg.Segmented(factory, segment_frames=SEGMENT_FRAMES).fit(demos)
    return FittedMotion(spec=spec, model=model, demos=demos)


def fit_transport(
    name: str, task: str, demos: Sequence[Demonstration], seed: int, **overrides: Any
) -> Any:
    """``name`` fitted on the transport segments of ``demos`` (the J_DTW protocol)."""
    return fit_segment_model(name, task, [transport_segment(d) for d in demos], seed, **overrides)


def fit_segment_model(
    name: str, task: str, segments: Sequence[Demonstration], seed: int, **overrides: Any
) -> Any:
    """``name`` fitted on transport segments (two frames: source, target) already split."""
    return make_method(name, task, seed, (1, 2), **overrides).fit(list(segments))


def generate_transport(
    model: Any, frames: Sequence[Frame], rng: np.random.Generator, reference: int | None = None
) -> Trajectory:
    """A transport-segment model's trajectory for ``frames``; ``reference`` (a demo index) for
    methods that transform a reference demo (they have ``select_reference``), ignored by the
    others, whose output does not depend on one."""
    if reference is not None and hasattr(model, "select_reference"):
        return model.generate(list(frames), rng=rng, reference=reference)  # type: ignore[no-any-return]
    return model.generate(list(frames), rng=rng)  # type: ignore[no-any-return]


def orientation_reference_order(
    demos: Sequence[Demonstration], frames: Sequence[Frame]
) -> list[int]:
    """Demo indices by how near their frame 2, seen from their frame 1, is to the new
    situation's (nearest first, ties by index). ``frames`` and each demo's frames are the two
    frames of one segment."""

    def rel(fs: Sequence[Frame]) -> NDArray[np.float64]:
        return fs[0].A.T @ (fs[1].b - fs[0].b)

    target = rel(frames)
    distances = [float(np.linalg.norm(rel(d.frames) - target)) for d in demos]
    return [int(i) for i in np.argsort(distances, kind="stable")]


def segment_slices(gripper: NDArray[np.float64] | None, n: int) -> list[slice]:
    """Point ranges of the reach (gripper open before the first close) and transport parts."""
    if gripper is None:
        return [slice(0, 0), slice(0, n)]
    closed = np.flatnonzero(np.asarray(gripper) >= 0.5)
    first = int(closed[0]) if closed.size else n
    return [slice(0, first), slice(first, n)]


def segment_orientations(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    rule: str,
    learned: Any = None,
) -> NDArray[np.float64]:
    """Orientations (T, 4) wxyz for a generated segment from its reference segment demo.

    Every rule slerps from ``Â1 A1^T R_0`` to ``Â2 A2^T R_end`` (``fwmg.slerp_orientations``);
    they differ in the schedule: ``slerp`` at the generated path's progress index ``d``,
    ``paced-slerp`` at ``alpha(d)``, the reference's rotation profile at the same progress (the
    hand turns when, along the path, the demonstrator turned, e.g. not during a straight
    insertion), ``authors`` by sample index (``fwmg.authors_schedule``: hold, turn over 40-60 %
    of the samples, hold). ``learned`` (the segment's ``fwmg.LearnedOrientation``, required for
    that rule) blends the frames' rigid predictions of the reference's orientation at the same
    progress ``d`` with its fitted relevances.
    """
    from fwmg.orientation import authors_schedule, rotation_profile

    assert ref.orientations is not None
    d = fwmg.progress_index(positions) if len(positions) > 1 else np.zeros(len(positions))
    if rule == "learned":
        return np.asarray(learned.orientations(ref, list(frames), d))
    if rule == "paced-slerp":
        profile = rotation_profile(ref.orientations)
        if profile[-1] > 0:
            d = np.interp(d, fwmg.progress_index(ref.positions), profile)
    elif rule == "authors":
        d = authors_schedule(len(positions))
    return fwmg.slerp_orientations(ref.orientations, list(ref.frames), list(frames), d)


def with_orientations(
    traj: Trajectory,
    frames: Sequence[Frame],
    demos: Sequence[Demonstration],
    rule: str = DEFAULT_ORIENTATION,
    reference: int | None = None,
    learned: Sequence[Any] | None = None,
) -> Trajectory:
    """``traj`` with orientations by ``rule`` (:data:`ORIENTATION_RULES`), per segment from one
    reference demo: ``reference``, or by default the training demo nearest to the new
    situation in the transport frames (:func:`orientation_reference_order`).

    Args:
        traj: a full generated motion (both segments, gripper set).
        frames: the situation's [start, source, target] frames.
        demos: the 3-frame training demos (with orientations).
        rule: ``paced-slerp``, ``slerp`` or ``method``.
        reference: index of the demo to take the orientations from (the transport segment's
            reference), or None.
        learned: one ``fwmg.LearnedOrientation`` per segment (rule ``learned`` only).
    """
    if rule not in ORIENTATION_RULES:
        raise ValueError(
            f"unknown orientation rule {rule!r}; valid rules: {', '.join(ORIENTATION_RULES)}."
        )
    if rule == "method" and traj.orientations is not None:
        return traj
    n = len(traj)
    Q = np.zeros((n, 4))
    split = [segments(d) for d in demos]
    # One reference for both segments: the grasp orientation relative to a symmetric container
    # differs between demos, so mixing references would make the hand turn at the grasp.
    a, b = SEGMENT_FRAMES[TRANSPORT]
    ref = reference
    if ref is None:
        ref = orientation_reference_order([s[TRANSPORT] for s in split], [frames[a], frames[b]])[0]
    for k, part in enumerate(segment_slices(traj.gripper, n)):
        if part.stop - part.start == 0:
            continue
        a, b = SEGMENT_FRAMES[k]
        Q[part] = segment_orientations(
            split[ref][k],
            [frames[a], frames[b]],
            traj.positions[part],
            rule,
            None if learned is None else learned[k],
        )
    return Trajectory(
        positions=traj.positions,
        orientations=Q,
        gripper=traj.gripper,
        time=traj.time,
        progress=traj.progress,
    )


def release_dwell(demos: Sequence[Demonstration]) -> tuple[float, float]:
    """(duration, sample spacing) in seconds of the demos' hold after the gripper opens.

    The segments end at the release; the demos then hold still while the fingers open. That
    hold is not a motion to learn but the plan needs it, otherwise the trial's retreat starts
    with the object still between the fingers.
    """
    durations, spacings = [], []
    for d in demos:
        if d.time is None or d.gripper is None:
            continue
        closed = np.asarray(d.gripper) >= 0.5
        opened = np.flatnonzero(closed[:-1] & ~closed[1:]) + 1
        if opened.size:
            durations.append(float(d.time[-1] - d.time[opened[-1]]))
        spacings.append(float(np.median(np.diff(d.time))))
    if not durations:
        return 0.0, 0.01
    return float(np.mean(durations)), float(np.mean(spacings)) if spacings else 0.01


def with_release_dwell(traj: Trajectory, duration: float, spacing: float) -> Trajectory:
    """``traj`` extended by holding its last pose, gripper open, for ``duration`` seconds."""
    n = round(duration / spacing) if spacing > 0 else 0
    if n <= 0 or traj.time is None or traj.orientations is None:
        return traj
    hold = np.repeat(traj.positions[-1:], n, axis=0)
    return Trajectory(
        positions=np.vstack([traj.positions, hold]),
        orientations=np.vstack([traj.orientations, np.repeat(traj.orientations[-1:], n, axis=0)]),
        gripper=np.concatenate([np.asarray(traj.gripper), np.zeros(n)]),
        time=np.concatenate([traj.time, traj.time[-1] + spacing * np.arange(1, n + 1)]),
    )


@dataclass(frozen=True)
class PlanCandidate:
    """One way to execute a fitted method's output: what may vary in the executed plan.

    Attributes:
        segments: the reference demo of each segment, for methods that transform one (the
            frame-weighted family); None for the others (TP-GMM, DMP, plugged-in methods),
            whose positions do not depend on a reference.
        orientation: the demo the plan's orientations come from (the transport segment's
            reference where there is one).
    """

    segments: tuple[int, ...] | None
    orientation: int

    @property
    def is_first(self) -> bool:
        """Every reference is demo 0 (the authors' rule)."""
        return self.orientation == 0 and all(r == 0 for r in self.segments or ())

    def row_fields(self) -> dict[str, Any]:
        return {
            "reference": None if self.segments is None else list(self.segments),
            "orientation_reference": self.orientation,
        }


def plan_candidates(motion: FittedMotion, frames: Sequence[Frame]) -> list[PlanCandidate]:
    """Every method's candidate plans, nearest first: for the frame-weighted family the choices
    of one reference demo per segment (``fwmg.Segmented.reference_candidates``), orientations
    from the transport reference; for every other method the demo its orientations come from
    (:func:`orientation_reference_order` in the transport frames)."""
    per_segment = getattr(motion.model, "reference_candidates", None)
    choices = [] if per_segment is None else list(per_segment(list(frames)))
    if choices:
        # The transport segment's reference (the last; a whole-demo model has one reference).
        return [PlanCandidate(tuple(c), int(c[-1])) for c in choices]
    a, b = SEGMENT_FRAMES[TRANSPORT]
    transports = [transport_segment(d) for d in motion.demos]
    order = orientation_reference_order(transports, [frames[a], frames[b]])
    return [PlanCandidate(None, i) for i in order]


def generate_motion(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    orientation: str = DEFAULT_ORIENTATION,
    candidate: PlanCandidate | None = None,
) -> Trajectory:
    """The full motion for ``frames``: reach + transport positions from the method, gripper
    from the segments, orientations by the rule ``orientation`` (:data:`ORIENTATION_RULES`)
    from the candidate's orientation reference, then the demos' hold after the release.

    ``candidate``: one of :func:`plan_candidates` (None: the first, the nearest).
    """
    if candidate is None:
        candidate = plan_candidates(motion, frames)[0]
    if candidate.segments is None:
        traj = motion.model.generate(list(frames), rng=rng)
    else:
        traj = motion.model.generate(list(frames), rng=rng, references=list(candidate.segments))
    learned = motion.learned_orientations() if orientation == "learned" else None
    traj = with_orientations(
        traj, frames, motion.demos, orientation, candidate.orientation, learned
    )
    return with_release_dwell(traj, *release_dwell(motion.demos))


PlanCheck = Callable[[Trajectory], bool]
"""Whether the robot can follow a generated motion (True: execute it)."""


@dataclass(frozen=True)
class ChosenPlan:
    """The motion a trial executes, and how it was chosen.

    Attributes:
        trajectory: the generated motion.
        candidate: the plan candidate it is (:func:`plan_candidates`).
        checked: plans checked before it (0: not checked, the ``nearest`` and ``first`` rules).
        feasible: what the check said of it; None when unchecked (False: no candidate passed,
            so the nearest is executed and fails as the check predicts).
    """

    trajectory: Trajectory
    candidate: PlanCandidate
    checked: int = 0
    feasible: bool | None = None

    @property
    def references(self) -> tuple[int, ...] | None:
        return self.candidate.segments

    def row_fields(self) -> dict[str, Any]:
        return {
            **self.candidate.row_fields(),
            "plans_checked": self.checked,
            "plan_feasible": self.feasible,
        }


def ik_check(task: str, situation: Any, env: Any = None) -> PlanCheck:
    """The robot's own look before it moves: the trial's IK over the plan, without physics
    or contacts (``envs.check_ik``); feasible when the trial would not report ``ik_failed``.
    ``env``: an ``envs.make(task, situation)`` to use (reset before each check), or None."""
    import envs
    from envs.plan import Plan

    env = envs.make(task, situation) if env is None else env

    def feasible(traj: Trajectory) -> bool:
        env.reset()
        failed_at, _ = envs.check_ik(task, situation, Plan.from_trajectory(traj), env=env)
        return failed_at is None

    return feasible


def choose_plan(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    options: PlanOptions,
    check: Callable[[], PlanCheck] | None = None,
) -> ChosenPlan:
    """The plan to execute for ``frames`` under ``options`` (:mod:`experiments.plan_options`),
    the same rule for every method.

    ``nearest``: the first of :func:`plan_candidates`, unchecked; ``first``: the candidate
    whose references are all demo 0, unchecked; ``feasible``: the candidates in order, the
    first that ``check()``'s predicate accepts, else the first. ``check`` makes the predicate
    (lazily: only when there is a choice to make); it is required for ``feasible``. A
    candidate whose plan equals one already checked (e.g. orientations the method makes
    itself) is not checked again.
    """
    candidates = plan_candidates(motion, frames)
    if options.reference == "nearest" or len(candidates) == 1:
        return ChosenPlan(
            generate_motion(motion, frames, rng, options.orientation, candidates[0]), candidates[0]
        )
    if options.reference == "first":
        first_demo = next(c for c in candidates if c.is_first)
        return ChosenPlan(
            generate_motion(motion, frames, rng, options.orientation, first_demo), first_demo
        )
    if check is None:
        raise ValueError("the 'feasible' reference rule needs a plan check.")
    feasible = check()
    first: Trajectory | None = None
    seen: list[Trajectory] = []
    for n, candidate in enumerate(candidates, start=1):
        traj = generate_motion(motion, frames, rng, options.orientation, candidate)
        first = traj if first is None else first
        if any(_same_plan(traj, other) for other in seen):
            continue
        seen.append(traj)
        if feasible(traj):
            return ChosenPlan(traj, candidate, n, True)
    assert first is not None
    return ChosenPlan(first, candidates[0], len(candidates), False)


def _same_plan(a: Trajectory, b: Trajectory) -> bool:
    return all(
        np.array_equal(x, y)  # type: ignore[arg-type]
        for x, y in (
            (a.positions, b.positions),
            (a.orientations, b.orientations),
            (a.gripper, b.gripper),
            (a.time, b.time),
        )
    )


def transport_part(traj: Trajectory) -> NDArray[np.float64]:
    """Positions of the transport segment of a generated motion (from the grasp point on)."""
    return traj.positions[segment_slices(traj.gripper, len(traj))[TRANSPORT]]


def jdtw(X: NDArray[np.float64], Y: NDArray[np.float64]) -> float:
    """The paper's J_DTW between two position sequences (normalised DTW, metres)."""
    return float(fwmg.dtw_distance(X, Y))


# --------------------------------------------------------------------------- trials

TRIAL_FIELDS = (
    "success",
    "reason",
    "detail",
    "contact",
    "tracking_error",
    "events",
    "sim_time_s",
    "plan_duration_s",
    "build_time_s",
)
"""Fields of ``TrialOutcome.to_dict()`` copied into a trial row."""


def choose_spec_plan(model: FittedMotion, spec: TrialSpec, env: Any = None) -> ChosenPlan:
    """:func:`choose_plan` for trial ``spec`` (its situation, seed and ``variant``); ``env``
    (the trial's scene, optional) is the one the IK check uses."""
    situation = situation_from_dict(spec.situation_params)
    return choose_plan(
        model,
        situation_frames(spec.task, situation),
        spec.rng(),
        PlanOptions.from_variant(spec.variant),
        functools.partial(ik_check, spec.task, situation, env),
    )


@dataclass(frozen=True)
class SimPipeline:
    """The runner's pipeline for simulated trials: fit per segment, generate, execute."""

    def fit(self, spec: FitSpec) -> FittedMotion:
        return fit_segmented(spec)

    def trial(self, model: FittedMotion, spec: TrialSpec) -> Row:
        import envs
        from envs.plan import Plan
        from envs.trial import run_trial

        situation = situation_from_dict(spec.situation_params)
        env = envs.make(spec.task, situation)  # one scene for the plan check and the trial
        chosen = choose_spec_plan(model, spec, env)
        traj = chosen.trajectory
        plan = Plan.from_trajectory(traj)
        env.reset()
        outcome = run_trial(spec.task, situation, plan, env=env)
        result = outcome.to_dict(include_log=False)
        row: Row = {k: result.get(k) for k in TRIAL_FIELDS}
        row.update(chosen.row_fields())
        row["settings"] = model.settings()
        row["success"] = bool(outcome.success)
        row["trial_wall_time_s"] = result.get("wall_time_s")
        row["plan_points"] = len(plan)
        row["dtw"] = None
        if spec.ground_truth:
            gt = transport_segment(load_demonstration(spec.ground_truth))
            row["dtw"] = jdtw(transport_part(traj), gt.positions)
        return row


def trial_specs(
    task: str,
    methods: Sequence[str],
    situation_set: str,
    situations: Sequence[Any],
    train_demos: Sequence[str],
    seed: int,
    ground_truth: Sequence[str] | None = None,
    options: PlanOptions | None = None,
) -> list[TrialSpec]:
    """One trial per (method, situation) of a task; ``options`` are the plans' rules
    (:class:`~experiments.plan_options.PlanOptions`), recorded as the trials' ``variant``."""
    variant = (options or PlanOptions()).variant
    revision = code_revision()
    specs = []
    for m in methods:
        fit = FitSpec(task=task, method=m, demos=tuple(str(p) for p in train_demos), seed=seed)
        for i, s in enumerate(situations):
            specs.append(
                TrialSpec(
                    task=task,
                    method=m,
                    situation_set=situation_set,
                    situation=i,
                    seed=seed,
                    fit=fit,
                    situation_params=s.to_dict(),
                    ground_truth=None if ground_truth is None else str(ground_truth[i]),
                    variant=variant,
                    revision=revision,
                )
            )
    return specs
