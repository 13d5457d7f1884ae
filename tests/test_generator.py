"""FrameWeightedGenerator: generation, reference selection, saving, subclassing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

import fwmg
from fwmg import (
    Demonstration,
    FitError,
    Frame,
    FrameWeightedGenerator,
    FwmgError,
    InvalidDemonstrationError,
    ModelFileError,
    NotFittedError,
    dtw_distance,
    make_synthetic_demos,
    situation_distance,
    transform_trajectory,
)


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    return make_synthetic_demos(6, np.random.default_rng(3))


@pytest.fixture(scope="module")
def model(demos: list[Demonstration]) -> FrameWeightedGenerator:
    return FrameWeightedGenerator(n_basis=10, spread=5.0).fit(demos[:2])


def test_generates_in_new_situations(
    model: FrameWeightedGenerator, demos: list[Demonstration]
) -> None:
    for demo in demos[2:]:
        traj = model.generate(demo.frames)
        assert traj.positions.shape == demo.positions.shape
        assert dtw_distance(demo.positions, traj.positions) < 1e-3
        assert traj.orientations is not None and traj.orientations.shape == (len(demo), 4)
        assert traj.progress is not None and traj.progress[-1] == 1.0
    assert isinstance(model, fwmg.Method)


def test_training_situation_reproduces_its_own_demo(
    model: FrameWeightedGenerator, demos: list[Demonstration]
) -> None:
    for i in range(2):
        assert model.select_reference(demos[i].frames) == i
        np.testing.assert_allclose(
            model.generate(demos[i].frames).positions, demos[i].positions, atol=1e-12
        )


def test_reference_selection_is_nearest_and_selectable(
    model: FrameWeightedGenerator, demos: list[Demonstration]
) -> None:
    frames = demos[4].frames
    distances = [situation_distance(d.frames, frames, model.rotation_weight) for d in demos[:2]]
    np.testing.assert_allclose(model.reference_distances(frames), distances, atol=1e-15)
    assert model.select_reference(frames) == int(np.argmin(distances))
    other = 1 - int(np.argmin(distances))
    X = demos[other].positions
    f2 = model.f2_relevance(fwmg.progress_index(X))
    expected = transform_trajectory(X, demos[other].frames, frames, f2)
    np.testing.assert_allclose(
        model.generate(frames, reference=other).positions, expected, atol=1e-12
    )
    with pytest.raises(FwmgError, match=r"valid demo indices: 0\.\.1"):
        model.generate(frames, reference=2)
    with pytest.raises(FwmgError, match="demo index"):
        model.generate(frames, reference=True)


def test_situation_distance_ignores_frame_1_pose(demos: list[Demonstration]) -> None:
    G = Frame.from_pose([0.3, -1.0, 2.0], [0.5, 0.5, -0.5, 0.5])
    a = demos[0].frames
    moved = [G.compose(f) for f in a]
    assert situation_distance(a, moved, 0.1) == pytest.approx(0.0, abs=1e-9)
    assert situation_distance(a, demos[1].frames, 0.1) > 0.05


def test_orientation_modes(model: FrameWeightedGenerator, demos: list[Demonstration]) -> None:
    frames = demos[3].frames
    slerp = model.generate(frames, orientation="slerp").orientations
    weighted = model.generate(frames, orientation="frame-weighted").orientations
    assert slerp is not None and weighted is not None
    assert model.generate(frames, orientation=None).orientations is None
    np.testing.assert_allclose(model.generate(frames).orientations, slerp)  # constructor default
    with pytest.raises(FwmgError, match="unknown orientation mode"):
        model.generate(frames, orientation="euler")  # type: ignore[arg-type]
    positions_only = [Demonstration(positions=d.positions, frames=d.frames) for d in demos[:2]]
    plain = FrameWeightedGenerator(max_iter=3).fit(positions_only)
    assert plain.generate(frames, orientation="slerp").orientations is None


def test_gripper_and_time_come_from_the_reference(demos: list[Demonstration]) -> None:
    timed = [
        Demonstration(
            positions=d.positions,
            frames=d.frames,
            gripper=np.ones(len(d)),
            time=np.arange(len(d)) * 0.1,
        )
        for d in demos[:2]
    ]
    traj = FrameWeightedGenerator(max_iter=3).fit(timed).generate(demos[4].frames)
    np.testing.assert_array_equal(traj.gripper, np.ones(len(timed[0])))
    np.testing.assert_allclose(traj.time, np.arange(len(timed[0])) * 0.1)


def test_weights_is_a_deprecated_name_of_f2_relevance(model: FrameWeightedGenerator) -> None:
    d = np.linspace(0, 1, 7)
    with pytest.warns(DeprecationWarning, match="f2_relevance"):
        f2 = model.weights(d)
    np.testing.assert_array_equal(f2, model.f2_relevance(d))


def test_f2_relevance_keeps_the_shape_of_d(model: FrameWeightedGenerator) -> None:
    assert model.f2_relevance(0.5).shape == ()
    assert model.f2_relevance(np.zeros((2, 3))).shape == (2, 3)
    assert model.w is not None and model.w.shape == (10,)


def test_unfitted_and_bad_input_raise(
    model: FrameWeightedGenerator, demos: list[Demonstration]
) -> None:
    fresh = FrameWeightedGenerator()
    with pytest.raises(NotFittedError, match="fit"):
        fresh.f2_relevance(0.5)
    with pytest.raises(NotFittedError, match="fit"):
        fresh.generate(demos[0].frames)
    with pytest.raises(NotFittedError, match="fit"):
        fresh.save("unused.npz")
    with pytest.raises(FitError, match="at least 2"):
        fresh.fit(demos[:1])
    with pytest.raises(InvalidDemonstrationError, match="needs 2 frames"):
        model.generate([demos[0].frames[0]])
    with pytest.raises(InvalidDemonstrationError, match=r"fwmg\.Frame"):
        model.generate([demos[0].frames[0], np.eye(4)])  # type: ignore[list-item]
    with pytest.raises(FwmgError, match="n_basis"):
        FrameWeightedGenerator(n_basis=0)
    with pytest.raises(FwmgError, match="orientation"):
        FrameWeightedGenerator(orientation="quat")  # type: ignore[arg-type]


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_save_load_round_trip(
    model: FrameWeightedGenerator, demos: list[Demonstration], tmp_path: Path, suffix: str
) -> None:
    path = tmp_path / f"model{suffix}"
    model.save(path)
    loaded = FrameWeightedGenerator.load(path)
    assert loaded.w is not None and model.w is not None
    np.testing.assert_array_equal(loaded.w, model.w)
    assert loaded.diagnostics == model.diagnostics
    assert loaded.n_basis == model.n_basis and loaded.spread == model.spread
    for demo in demos[2:4]:
        a, b = model.generate(demo.frames), loaded.generate(demo.frames)
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_allclose(a.orientations, b.orientations, atol=1e-15)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left behind


def test_load_rejects_bad_files(model: FrameWeightedGenerator, tmp_path: Path) -> None:
    with pytest.raises(ModelFileError, match="does not exist"):
        FrameWeightedGenerator.load(tmp_path / "missing.npz")
    with pytest.raises(ModelFileError, match=r"\.npz, \.json"):
        model.save(tmp_path / "model.pkl")
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{not json")
    with pytest.raises(ModelFileError, match="corrupt"):
        FrameWeightedGenerator.load(corrupt)
    other = tmp_path / "other.npz"
    np.savez(other, __meta__=np.array('{"kind": "something-else", "version": 1}'))
    with pytest.raises(ModelFileError, match=r"is not a fwmg\.FrameWeightedGenerator"):
        FrameWeightedGenerator.load(other)


class _ConstantRelevance(FrameWeightedGenerator):
    """An ablation the way stream B writes them: only f2_relevance and the fit change."""

    def __init__(self, value: float, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.value = value

    def f2_relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        return np.full(np.shape(d), self.value)

    def _fit_relevance(self, demos: list[Demonstration]) -> None:  # type: ignore[override]
        self.diagnostics = None
        self.objective = self._evaluate(demos)


def test_subclass_changes_only_the_relevance(demos: list[Demonstration]) -> None:
    rigid = _ConstantRelevance(0.0).fit(demos[:2])
    assert rigid.w is None and rigid.objective > 1e-3
    frames = demos[4].frames
    reference = rigid.select_reference(frames)
    traj = rigid.generate(frames)
    expected = frames[0].to_world(demos[reference].frames[0].to_local(demos[reference].positions))
    np.testing.assert_allclose(traj.positions, expected, atol=1e-12)


# Reference rules -------------------------------------------------------------------------------


def test_reference_rule_first_and_index_transform_that_demo(demos: list[Demonstration]) -> None:
    train = demos[:3]
    nearest = FrameWeightedGenerator().fit(train)
    new = demos[4].frames
    for rule, expected in (("first", 0), (2, 2), ("nearest", nearest.select_reference(new))):
        model = FrameWeightedGenerator(reference=rule).fit(train)
        assert model.select_reference(new) == expected
        np.testing.assert_array_equal(
            model.generate(new).positions, nearest.generate(new, reference=expected).positions
        )
        order = model.reference_order(new)
        assert order[0] == expected and sorted(order) == [0, 1, 2]


def test_reference_order_after_the_rule_is_by_distance(demos: list[Demonstration]) -> None:
    model = FrameWeightedGenerator(reference="first").fit(demos[:4])
    new = demos[5].frames
    distances = model.reference_distances(new)
    rest = model.reference_order(new)[1:]
    assert list(distances[rest]) == sorted(distances[rest])


@pytest.mark.parametrize("rule", ["farthest", -1, 1.5, True])
def test_unknown_reference_rule_lists_the_valid_ones(rule: object) -> None:
    with pytest.raises(FwmgError, match="valid: nearest, first or a demo index"):
        FrameWeightedGenerator(reference=rule)  # type: ignore[arg-type]


def test_reference_index_beyond_the_demos_fails_at_generation(
    demos: list[Demonstration],
) -> None:
    model = FrameWeightedGenerator(reference=5).fit(demos[:2])
    with pytest.raises(FwmgError, match="below 2"):
        model.generate(demos[3].frames)


def test_reference_rule_is_saved_with_the_model(demos: list[Demonstration], tmp_path: Path) -> None:
    model = FrameWeightedGenerator(reference="first").fit(demos[:2])
    model.save(tmp_path / "m.npz")
    loaded = FrameWeightedGenerator.load(tmp_path / "m.npz")
    assert loaded.reference == "first"
    np.testing.assert_array_equal(
        loaded.generate(demos[3].frames).positions, model.generate(demos[3].frames).positions
    )
