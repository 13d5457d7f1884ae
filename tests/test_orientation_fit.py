"""Learned orientation: gradient, rigidity, the K=2 reduction, recovery, the aligned error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import fwmg
from fwmg import Demonstration, FrameWeightedGenerator, LearnedOrientation
from fwmg.orientation_fit import (
    OrientationObjective,
    aligned_orientation_error,
    orientations_at_progress,
)
from fwmg.quaternion import rotations_to_wxyz
from fwmg.synthetic import make_synthetic_frame_demos


@pytest.fixture(scope="module", params=[2, 3])
def demos(request: pytest.FixtureRequest) -> list[Demonstration]:
    return make_synthetic_frame_demos(5, np.random.default_rng(2), request.param, 80)


def test_gradient_matches_finite_differences(demos: list[Demonstration]) -> None:
    K = demos[0].n_frames
    position = FrameWeightedGenerator(orientation=None).fit(demos[:3])
    objective = OrientationObjective(demos[:3], position.relevance)
    V = np.random.default_rng(0).uniform(0.0, 0.15, size=(K - 1, 10))
    v = V[0] if K == 2 else V
    _, grad = objective.value_and_gradient(v)
    numeric = np.zeros_like(v)
    for idx in np.ndindex(v.shape):
        step = np.zeros_like(v)
        step[idx] = 1e-7
        numeric[idx] = (objective.value(v + step) - objective.value(v - step)) / 2e-7
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-8)


def test_fit_beats_the_fixed_rules_on_validation(demos: list[Demonstration]) -> None:
    model = FrameWeightedGenerator(orientation="learned").fit(demos[:2])
    assert model.orientation_model is not None
    lo = model.orientation_model
    assert lo.diagnostics is not None
    assert lo.diagnostics.objective < 0.2 * lo.diagnostics.initial_objective
    G = lo.relevance(np.linspace(0.0, 1.0, 50))
    assert G.shape == (50, demos[0].n_frames)
    np.testing.assert_allclose(G.sum(axis=1), 1.0, atol=1e-12)
    errors: dict[str, list[float]] = {"slerp": [], "learned": []}
    for demo in demos[2:]:
        assert demo.orientations is not None
        for mode in errors:
            traj = model.generate(demo.frames, orientation=mode)  # type: ignore[arg-type]
            assert traj.orientations is not None
            errors[mode].append(
                aligned_orientation_error(
                    demo.positions, demo.orientations, traj.positions, traj.orientations
                )
            )
    assert np.mean(errors["learned"]) < 0.5 * np.mean(errors["slerp"])


def test_rigid_with_frame_k_where_its_orientation_relevance_is_one(
    demos: list[Demonstration],
) -> None:
    position = FrameWeightedGenerator(orientation=None).fit(demos[:2])
    lo = LearnedOrientation().fit(demos[:2], position.relevance)
    K = demos[0].n_frames
    ref, new = demos[0], demos[3].frames
    assert ref.orientations is not None
    for k in range(K):
        V = np.zeros((K - 1, 10))
        if k > 0:
            V[k - 1] = np.linalg.lstsq(fwmg.rbf_basis(np.linspace(0, 1, 200)), np.ones(200))[0]
        lo.v = V[0] if K == 2 else V
        Q = lo.orientations(ref, new)
        expected = Rotation.from_matrix(new[k].A @ ref.frames[k].A.T) * Rotation.from_quat(
            ref.orientations[:, [1, 2, 3, 0]]
        )
        angle = (Rotation.from_quat(Q[:, [1, 2, 3, 0]]).inv() * expected).magnitude()
        assert angle.max() < 1e-4  # the least-squares constant is 1 to ~1e-5


def test_save_load_keeps_the_orientation_model(demos: list[Demonstration], tmp_path: Path) -> None:
    model = FrameWeightedGenerator(orientation="learned").fit(demos[:2])
    model.save(tmp_path / "m.json")
    loaded = FrameWeightedGenerator.load(tmp_path / "m.json")
    a = model.generate(demos[3].frames).orientations
    b = loaded.generate(demos[3].frames).orientations
    np.testing.assert_allclose(a, b, atol=1e-12)  # type: ignore[arg-type]


def test_learned_needs_a_learned_fit(demos: list[Demonstration]) -> None:
    model = FrameWeightedGenerator().fit(demos[:2])
    with pytest.raises(fwmg.NotFittedError, match="learned"):
        model.generate(demos[3].frames, orientation="learned")
    assert model.generate(demos[3].frames, orientation=None).orientations is None


def test_aligned_error_is_the_angle_of_a_constant_offset() -> None:
    X = np.cumsum(np.random.default_rng(0).normal(size=(30, 3)), axis=0)
    Q = rotations_to_wxyz(Rotation.random(30, random_state=3))
    assert aligned_orientation_error(X, Q, X, Q) == pytest.approx(0.0, abs=1e-6)
    turned = rotations_to_wxyz(
        Rotation.from_quat(Q[:, [1, 2, 3, 0]]) * Rotation.from_euler("z", 10, degrees=True)
    )
    assert aligned_orientation_error(X, Q, X, turned) == pytest.approx(10.0, abs=1e-9)


def test_orientations_at_progress_interpolates_the_samples() -> None:
    Q = rotations_to_wxyz(Rotation.from_euler("z", [[0], [40], [80]], degrees=True))
    d = np.array([0.0, 0.5, 1.0])
    np.testing.assert_allclose(np.abs(np.sum(orientations_at_progress(Q, d, d) * Q, axis=1)), 1.0)
    mid = orientations_at_progress(Q, d, [0.25])
    angle = Rotation.from_quat(mid[:, [1, 2, 3, 0]]).as_euler("xyz", degrees=True)[0, 2]
    assert angle == pytest.approx(20.0)
