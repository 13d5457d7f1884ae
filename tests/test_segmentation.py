"""Segmentation at gripper events and the generic Segmented wrapper."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fwmg import (
    TPGMM,
    Demonstration,
    Frame,
    FrameWeightedGenerator,
    FwmgError,
    InvalidDemonstrationError,
    NotFittedError,
    ReferenceMethod,
    Segmented,
    Trajectory,
    gripper_events,
    situation_distance,
    split_at_gripper_events,
)


def _line(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    return np.linspace(a, b, n)


def pick_place_demo(rng: np.random.Generator) -> Demonstration:
    """Frames [start, source, target]; reach (open), transport (closed), retreat (open)."""
    start = Frame(np.eye(3), np.array([0.3, -0.3, 0.5]) + rng.uniform(-0.05, 0.05, 3))
    source = Frame(
        Rotation.from_euler("z", rng.uniform(-1, 1)).as_matrix(),
        np.array([0.5, -0.1, 0.1]) + rng.uniform(-0.1, 0.1, 3),
    )
    target = Frame(
        Rotation.from_euler("xz", rng.uniform(-0.5, 0.5, 2)).as_matrix(),
        np.array([0.5, 0.3, 0.4]) + rng.uniform(-0.1, 0.1, 3),
    )
    grasp = source.to_world([0.0, 0.0, 0.02])
    above = source.to_world([0.0, 0.0, 0.2])
    place = target.to_world([0.0, 0.0, 0.05])
    lift = target.to_world([0.0, 0.0, 0.25])
    reach = np.concatenate([_line(start.b, above, 20), _line(above, grasp, 11)[1:]])
    transport = np.concatenate(
        [_line(grasp, above, 11)[1:], _line(above, lift, 30)[1:], _line(lift, place, 11)[1:]]
    )
    retreat = _line(place, lift, 8)[1:]
    positions = np.concatenate([reach, transport, retreat])
    gripper = np.zeros(len(positions))
    gripper[len(reach) : len(reach) + len(transport)] = 1.0  # closes after arriving at the grasp
    return Demonstration(
        positions=positions,
        frames=[start, source, target],
        gripper=gripper,
        time=np.arange(len(positions)) * 0.05,
        metadata={"id": int(rng.integers(1000))},
    )


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    rng = np.random.default_rng(8)
    return [pick_place_demo(rng) for _ in range(3)]


def test_split_at_close_and_open(demos: list[Demonstration]) -> None:
    demo = demos[0]
    close, release = gripper_events(demo.gripper)
    reach, transport = split_at_gripper_events(demo)
    assert len(reach) == close + 1 and len(transport) == release - close + 1
    np.testing.assert_array_equal(reach.positions, demo.positions[: close + 1])
    np.testing.assert_array_equal(transport.positions, demo.positions[close : release + 1])
    np.testing.assert_array_equal(reach.positions[-1], transport.positions[0])  # shared event point
    assert reach.frames[0] is demo.frames[0] and reach.frames[1] is demo.frames[1]
    assert transport.frames[0] is demo.frames[1] and transport.frames[1] is demo.frames[2]
    assert reach.gripper[-1] == 1.0 and np.all(reach.gripper[:-1] == 0)
    assert np.all(transport.gripper[:-1] == 1) and transport.gripper[-1] == 0.0
    assert reach.metadata["segment"] == 0 and transport.metadata["id"] == demo.metadata["id"]


def test_split_rejects_bad_demos(demos: list[Demonstration]) -> None:
    demo = demos[0]
    with pytest.raises(InvalidDemonstrationError, match="gripper command"):
        split_at_gripper_events(Demonstration(positions=demo.positions, frames=demo.frames))
    open_only = Demonstration(
        positions=demo.positions, frames=demo.frames, gripper=np.zeros(len(demo))
    )
    with pytest.raises(InvalidDemonstrationError, match="gripper events"):
        split_at_gripper_events(open_only)
    with pytest.raises(InvalidDemonstrationError, match="out of range"):
        split_at_gripper_events(demo, [(0, 1), (1, 3)])


def test_segmented_fwmg_reproduces_a_training_demo_up_to_release(
    demos: list[Demonstration],
) -> None:
    model = Segmented(FrameWeightedGenerator).fit(demos)
    demo = demos[1]
    release = gripper_events(demo.gripper)[1]
    traj = model.generate(demo.frames)
    np.testing.assert_allclose(traj.positions, demo.positions[: release + 1], atol=1e-12)
    np.testing.assert_array_equal(traj.gripper, demo.gripper[: release + 1])
    np.testing.assert_allclose(traj.time, demo.time[: release + 1], atol=1e-12)
    assert len(model.methods) == 2 and all(
        isinstance(m, FrameWeightedGenerator) for m in model.methods
    )


def test_segmented_output_is_continuous_in_a_new_situation(demos: list[Demonstration]) -> None:
    model = Segmented(FrameWeightedGenerator).fit(demos[:2])
    new = demos[2]
    traj = model.generate(new.frames)
    steps = np.linalg.norm(np.diff(traj.positions, axis=0), axis=1)
    join = len(model.generate_segments(new.frames)[0]) - 1
    assert steps[join - 1] < 3 * np.median(steps) and steps[join] < 3 * np.median(steps)
    assert np.all(steps < 0.05)
    assert traj.gripper[0] == 0.0 and traj.gripper[join] == 1.0 and traj.gripper[-1] == 0.0
    np.testing.assert_allclose(traj.positions[0], new.positions[0], atol=1e-12)  # start frame


class _Line:
    """A toy method: a straight line between two fixed points, whatever the frames."""

    def __init__(self, a: Sequence[float], b: Sequence[float]) -> None:
        self.a, self.b = np.asarray(a, float), np.asarray(b, float)

    def fit(self, demos: Sequence[Demonstration]) -> _Line:
        return self

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        return Trajectory(positions=np.linspace(self.a, self.b, 21))


def test_join_shifts_the_later_segment_and_fades_the_offset(demos: list[Demonstration]) -> None:
    lines = iter([_Line([0, 0, 0], [1, 0, 0]), _Line([1, 0.1, 0], [1, 1.1, 0])])
    model = Segmented(lambda: next(lines), blend_fraction=0.5).fit(demos)
    traj = model.generate(demos[0].frames)
    second = traj.positions[20:]
    np.testing.assert_allclose(second[0], [1, 0, 0], atol=1e-15)  # starts where segment 0 ended
    np.testing.assert_allclose(second[5], [1, 0.25 + 0.1 * 0.5, 0], atol=1e-12)  # half faded
    np.testing.assert_allclose(second[10:], np.linspace([1, 0.6, 0], [1, 1.1, 0], 11), atol=1e-12)
    assert traj.orientations is None and traj.time is None


def test_works_with_tpgmm(demos: list[Demonstration]) -> None:
    traj = Segmented(lambda: TPGMM(n_components=3)).fit(demos).generate(demos[0].frames)
    assert traj.positions.shape[1] == 3 and np.all(np.isfinite(traj.positions))
    assert traj.gripper is not None and traj.gripper[0] == 0.0 and traj.gripper[-1] == 0.0


def test_one_factory_per_segment_builds_each_segment_its_own_method(
    demos: list[Demonstration],
) -> None:
    model = Segmented([FrameWeightedGenerator, lambda: TPGMM(n_components=3)]).fit(demos)
    assert isinstance(model.methods[0], FrameWeightedGenerator)
    assert isinstance(model.methods[1], TPGMM)
    with pytest.raises(FwmgError, match="one per segment"):
        Segmented([FrameWeightedGenerator])


def test_segmented_bad_use_raises(demos: list[Demonstration]) -> None:
    with pytest.raises(NotFittedError, match="fit"):
        Segmented(FrameWeightedGenerator).generate(demos[0].frames)
    with pytest.raises(FwmgError, match="blend_fraction"):
        Segmented(FrameWeightedGenerator, blend_fraction=2.0)
    model = Segmented(FrameWeightedGenerator).fit(demos)
    with pytest.raises(InvalidDemonstrationError, match="3 frames"):
        model.generate(demos[0].frames[:2])
    with pytest.raises(InvalidDemonstrationError, match="out of range"):
        Segmented(FrameWeightedGenerator, segment_frames=[(0, 5)]).fit(demos)


def test_reference_candidates_cover_every_choice_nearest_first(
    demos: list[Demonstration],
) -> None:
    model = Segmented(FrameWeightedGenerator).fit(demos)
    new = pick_place_demo(np.random.default_rng(21)).frames
    pairs = [[new[a], new[b]] for a, b in model.segment_frames]
    candidates = model.reference_candidates(new)
    # Brute force: every (reach, transport) choice, by the summed situation distances.
    distance = {
        (i, j): situation_distance(demos[i].frames[:2], pairs[0], 0.1)
        + situation_distance(demos[j].frames[1:], pairs[1], 0.1)
        for i in range(3)
        for j in range(3)
    }
    assert sorted(candidates) == sorted(distance) and len(set(candidates)) == 9
    totals = [distance[c] for c in candidates]
    assert totals == pytest.approx(sorted(totals), abs=1e-12)
    nearest = tuple(m.select_reference(p) for m, p in zip(model.methods, pairs))
    assert candidates[0] == nearest


def test_generate_with_references_uses_them_per_segment(demos: list[Demonstration]) -> None:
    model = Segmented(FrameWeightedGenerator).fit(demos)
    new = pick_place_demo(np.random.default_rng(22)).frames
    np.testing.assert_array_equal(
        model.generate(new, references=model.reference_candidates(new)[0]).positions,
        model.generate(new).positions,
    )
    for refs in [(0, 2), (2, 1), (None, 0)]:
        parts = model.generate_segments(new, references=refs)
        for k, (method, (a, b)) in enumerate(zip(model.methods, model.segment_frames)):
            ref = refs[k]
            expected = method.generate([new[a], new[b]], reference=ref)
            np.testing.assert_array_equal(parts[k].positions, expected.positions)
    # Reference 2's transport segment, mapped into demo 2's own situation, is demo 2's.
    release = gripper_events(demos[2].gripper)[1]
    traj = model.generate(demos[2].frames, references=(2, 2))
    np.testing.assert_allclose(traj.positions, demos[2].positions[: release + 1], atol=1e-12)


def test_references_bad_use_raises(demos: list[Demonstration]) -> None:
    model = Segmented(FrameWeightedGenerator).fit(demos)
    frames = demos[0].frames
    with pytest.raises(FwmgError, match=r"one demo index .* per segment: 2 segments, got 1"):
        model.generate(frames, references=[0])
    with pytest.raises(FwmgError, match=r"valid demo indices: 0\.\.2"):
        model.generate(frames, references=[0, 3])
    tpgmm = Segmented(lambda: TPGMM(n_components=3)).fit(demos)
    assert isinstance(model.methods[0], ReferenceMethod)
    assert not isinstance(tpgmm.methods[0], ReferenceMethod)
    assert tpgmm.reference_candidates(frames) == []
    with pytest.raises(FwmgError, match="segment 0's method \\(TPGMM\\) has no reference demos"):
        tpgmm.generate(frames, references=[0, None])
    with pytest.raises(NotFittedError, match="fit"):
        Segmented(FrameWeightedGenerator).reference_candidates(frames)
