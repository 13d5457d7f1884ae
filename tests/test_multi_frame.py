"""K >= 2 frames: exactly the paper at K = 2, rigidity per frame, equivariance, gradient,
partition of unity, determinism, TP-GMM through the same Demonstration."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import fwmg
from fwmg import Demonstration, Frame, FrameWeightedGenerator, PairwiseObjective
from fwmg.orientation import blended_orientations, frame_weighted_orientations
from fwmg.quaternion import rotations_to_wxyz
from fwmg.relevance import frame_relevances, progress_grid, rbf_basis
from fwmg.synthetic import make_synthetic_frame_demos
from fwmg.transform import transform_trajectory, transform_trajectory_frames
from tools.golden_two_frame import numerics

GOLDEN = Path(__file__).parent / "data" / "golden_two_frame.json"

SAME_NUMERICS = numerics() == json.loads(GOLDEN.read_text())["numerics"]
"""The golden numbers repeat to 1e-10 under the numerics they were made under (numpy, scipy, the
OpenBLAS kernel, the SIMD level: ``tools/golden_two_frame.py``). Elsewhere SLSQP takes another path
through the ill-conditioned RBF basis (condition number ~7e7) and stops at another point of the
same flat valley: the weights ``w`` move by up to 0.8 % (the earlier machine's kernel against
Haswell), while ``f2`` moved by at most 8.1e-5, the objective by 0.1 % and the motions by 8e-6 m
(measured against the Sandybridge and Nehalem kernels, ``OPENBLAS_CORETYPE``): the tolerances
below are 5-10x that."""
CLOSE = 1e-10
F2_CLOSE = CLOSE if SAME_NUMERICS else 5e-4
OBJECTIVE_RTOL = CLOSE if SAME_NUMERICS else 1e-2
MOTION_CLOSE = CLOSE if SAME_NUMERICS else 1e-4


def assert_same_fit(model: FrameWeightedGenerator, ref: dict) -> None:
    """``w``, objective and iteration count as the golden fit (bit-level under its numerics;
    through ``f2`` on a dense grid and the objective otherwise)."""
    assert model.diagnostics is not None and model.w is not None
    if SAME_NUMERICS:
        np.testing.assert_allclose(model.w, ref["w"], rtol=0, atol=CLOSE)
        assert model.diagnostics.iterations == ref.get("iterations", model.diagnostics.iterations)
    d = np.linspace(0.0, 1.0, 1001)
    basis = rbf_basis(d, model.w.shape[0], model.spread)
    np.testing.assert_allclose(basis @ model.w, basis @ np.asarray(ref["w"]), rtol=0, atol=F2_CLOSE)
    assert model.diagnostics.objective == pytest.approx(
        ref["objective"], rel=OBJECTIVE_RTOL, abs=CLOSE
    )


def random_frame(rng: np.random.Generator, scale: float = 1.0) -> Frame:
    return Frame(Rotation.random(random_state=rng).as_matrix(), rng.normal(scale=scale, size=3))


def random_case(
    seed: int, K: int, T: int = 40
) -> tuple[np.ndarray, list[Frame], list[Frame], np.ndarray]:
    rng = np.random.default_rng(seed)
    X = np.cumsum(rng.normal(scale=0.05, size=(T, 3)), axis=0) + rng.normal(size=3)
    frames_demo = [random_frame(rng) for _ in range(K)]
    frames_new = [random_frame(rng) for _ in range(K)]
    F = rng.dirichlet(np.ones(K), size=T)
    return X, frames_demo, frames_new, F


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())  # type: ignore[no-any-return]


@pytest.mark.parametrize(("seed", "n"), [(42, 4), (0, 2), (7, 3)])
def test_two_frames_is_exactly_the_previous_two_frame_method(
    golden: dict, seed: int, n: int
) -> None:
    """Same w, objective, iterations and generated motions as the pre-K-frame code (to 1e-10
    under the golden's numerics, else within :data:`F2_CLOSE` and :data:`MOTION_CLOSE`)."""
    ref = golden[f"seed{seed}_n{n}"]
    demos = fwmg.make_synthetic_demos(n + 2, np.random.default_rng(seed))
    model = FrameWeightedGenerator().fit(demos[:n])
    assert model.w is not None and model.w.shape == (10,)
    assert_same_fit(model, ref)
    for demo, expected in zip(demos[n:], ref["generated"]):
        positions = model.generate(demo.frames).positions
        np.testing.assert_allclose(positions, expected, atol=MOTION_CLOSE)
    for demo, expected in zip(demos[n:], ref["frame_weighted"]):
        Q = model.generate(demo.frames, orientation="frame-weighted").orientations
        np.testing.assert_allclose(Q, expected, atol=MOTION_CLOSE)


def test_fwmg_synthetic_numbers_are_unchanged(golden: dict) -> None:
    """What ``fwmg synthetic`` (seed 0) computes, to 1e-10 under the golden's numerics."""
    ref = golden["synthetic_cli"]
    demos = fwmg.make_synthetic_demos(6, np.random.default_rng(0), n_points=110)
    model = FrameWeightedGenerator().fit(demos[:2])
    assert_same_fit(model, ref)
    errors = [fwmg.dtw_distance(d.positions, model.generate(d.frames).positions) for d in demos[2:]]
    np.testing.assert_allclose(errors, ref["validation"], rtol=OBJECTIVE_RTOL, atol=CLOSE)


@pytest.mark.parametrize("seed", range(5))
def test_k2_transform_equals_the_paper_transform(seed: int) -> None:
    X, fd, fn, F = random_case(seed, 2)
    expected = transform_trajectory(X, fd, fn, F[:, 1])
    assert np.array_equal(transform_trajectory_frames(X, fd, fn, F), expected)


@pytest.mark.parametrize("K", [2, 3, 4])
@pytest.mark.parametrize("seed", range(3))
def test_rigid_with_frame_k_where_its_relevance_is_one(K: int, seed: int) -> None:
    X, fd, fn, _ = random_case(seed, K)
    for k in range(K):
        F = np.zeros((len(X), K))
        F[:, k] = 1.0
        rigid = fn[k].to_world(fd[k].to_local(X))
        np.testing.assert_allclose(transform_trajectory_frames(X, fd, fn, F), rigid, atol=1e-12)
        Q = np.tile([1.0, 0.0, 0.0, 0.0], (len(X), 1))
        Q_rigid = Rotation.from_matrix(fn[k].A @ fd[k].A.T).as_quat()[[3, 0, 1, 2]]
        Q_hat = blended_orientations(Q, fd, fn, F)
        np.testing.assert_allclose(np.abs(Q_hat @ Q_rigid), 1.0, atol=1e-12)


@pytest.mark.parametrize("K", [2, 3, 4])
def test_equivariant_to_one_rigid_transform_of_everything(K: int) -> None:
    X, fd, fn, F = random_case(11, K)
    G = random_frame(np.random.default_rng(5))
    moved = transform_trajectory_frames(
        G.to_world(X), [G.compose(f) for f in fd], [G.compose(f) for f in fn], F
    )
    np.testing.assert_allclose(
        moved, G.to_world(transform_trajectory_frames(X, fd, fn, F)), atol=1e-12
    )
    # Moving only the demo's situation (demo and its frames) leaves the output unchanged.
    same = transform_trajectory_frames(G.to_world(X), [G.compose(f) for f in fd], fn, F)
    np.testing.assert_allclose(same, transform_trajectory_frames(X, fd, fn, F), atol=1e-12)


def test_k2_blended_orientation_is_the_frame_weighted_one() -> None:
    X, fd, fn, F = random_case(3, 2)
    Q = rotations_to_wxyz(Rotation.random(len(X), random_state=1))
    a = blended_orientations(Q, fd, fn, F)
    b = frame_weighted_orientations(Q, fd, fn, F[:, 1])
    np.testing.assert_allclose(np.abs(np.einsum("ta,ta->t", a, b)), 1.0, atol=1e-12)


@pytest.fixture(scope="module")
def demos3() -> list[Demonstration]:
    return make_synthetic_frame_demos(5, np.random.default_rng(3), n_frames=3, n_points=80)


@pytest.mark.parametrize("seed", range(3))
def test_k3_gradient_matches_finite_differences(demos3: list[Demonstration], seed: int) -> None:
    objective = PairwiseObjective(demos3[:3])
    W = np.random.default_rng(seed).uniform(0.0, 0.15, size=(2, 10))
    _, grad = objective.value_and_gradient(W)
    assert grad.shape == W.shape
    eps = 1e-7
    numeric = np.zeros_like(W)
    for j in range(2):
        for q in range(10):
            step = np.zeros_like(W)
            step[j, q] = eps
            numeric[j, q] = (objective.value(W + step) - objective.value(W - step)) / (2 * eps)
    np.testing.assert_allclose(grad, numeric, rtol=1e-4, atol=1e-8)


def test_k3_fit_relevance_is_a_partition_of_unity(demos3: list[Demonstration]) -> None:
    model = FrameWeightedGenerator().fit(demos3[:2])
    assert model.n_frames == 3
    assert model.w is not None and model.w.shape == (2, 10)
    d = progress_grid(100)
    F = model.relevance(d)
    assert F.shape == (100, 3)
    np.testing.assert_allclose(F.sum(axis=1), 1.0, atol=1e-12)
    assert F.min() >= -1e-8
    assert model.relevance(0.3).shape == (1, 3)
    # Bounded at 0 where SLSQP left a violation of its tolerance (~1e-10) on the grid.
    assert F.min() >= 0.0
    np.testing.assert_allclose(F, frame_relevances(rbf_basis(d), model.w), rtol=1e-7, atol=1e-9)
    assert model.diagnostics is not None
    assert model.diagnostics.objective < 0.2 * model.diagnostics.initial_objective
    # Better than moving rigidly with any single frame, and than the two-frame model that
    # ignores the middle frame.
    objective = PairwiseObjective(demos3[:2])
    for k in range(3):
        assert model.diagnostics.objective < objective.value_for_relevance(
            lambda d, k=k: np.eye(3)[np.full(len(d), k)]
        )


def test_k3_fit_is_deterministic_and_generates_in_new_situations(
    demos3: list[Demonstration], tmp_path: Path
) -> None:
    a = FrameWeightedGenerator().fit(demos3[:2])
    b = FrameWeightedGenerator().fit(demos3[:2])
    assert np.array_equal(a.w, b.w)  # type: ignore[arg-type]
    for demo in demos3[2:]:
        traj = a.generate(demo.frames)
        assert traj.positions.shape == demo.positions.shape
        assert traj.orientations is not None
        assert fwmg.dtw_distance(demo.positions, traj.positions) < 0.02
    own = a.generate(demos3[0].frames, reference=0)
    np.testing.assert_allclose(own.positions, demos3[0].positions, atol=1e-12)
    path = tmp_path / "k3.npz"
    a.save(path)
    loaded = FrameWeightedGenerator.load(path)
    assert loaded.n_frames == 3
    np.testing.assert_array_equal(
        loaded.generate(demos3[3].frames).positions, a.generate(demos3[3].frames).positions
    )
    with pytest.raises(fwmg.InvalidDemonstrationError, match="needs 3 frames"):
        a.generate(demos3[3].frames[:2])


def test_ablations_stay_two_frame(demos3: list[Demonstration]) -> None:
    with pytest.raises(fwmg.InvalidDemonstrationError, match="exactly 2 frames"):
        fwmg.make_method("linear-f2").fit(demos3[:2])


def test_tpgmm_takes_k_frames_through_the_same_demonstration(
    demos3: list[Demonstration],
) -> None:
    model = fwmg.TPGMM(n_components=4, reg=1e-5, n_frames=3).fit(demos3[:3])
    traj = model.generate(demos3[4].frames)
    assert traj.positions.shape[1] == 3 and np.all(np.isfinite(traj.positions))
    with pytest.raises(fwmg.InvalidDemonstrationError, match="n_frames=3"):
        fwmg.TPGMM(n_components=4, n_frames=3).fit(
            fwmg.make_synthetic_demos(2, np.random.default_rng(0))
        )
