"""TP-GMM: EM monotonicity, Gaussian algebra, reproduction, invariance, determinism, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import multivariate_normal

from fwmg import (
    TPGMM,
    Demonstration,
    FitError,
    Frame,
    InvalidDemonstrationError,
    NotFittedError,
    Trajectory,
)
from fwmg.baselines.gmr import gaussian_mixture_regression, product_of_gaussians, task_parameters
from fwmg.generator import situation_distance


def _random_frames(rng: np.random.Generator) -> list[Frame]:
    source = Frame(
        Rotation.from_euler("z", rng.uniform(-1, 1)).as_matrix(), [*rng.uniform(-0.2, 0.2, 2), 0.0]
    )
    target = Frame(
        Rotation.from_euler("xyz", rng.uniform(-0.5, 0.5, 3)).as_matrix(),
        np.array([0.6, 0.0, 0.2]) + rng.uniform(-0.2, 0.2, 3),
    )
    return [source, target]


def _demo(
    frames: list[Frame], T: int = 120, noise: float = 0.0, rng: np.random.Generator | None = None
) -> Demonstration:
    """Blend of a lift path held in frame 1 and an approach path held in frame 2."""
    d = np.linspace(0.0, 1.0, T)
    w = 1.0 / (1.0 + np.exp(-12.0 * (d - 0.5)))
    p1 = frames[0].to_world(np.c_[0.1 * d, 0.02 * d, 0.3 * np.sin(np.pi * d)])
    p2 = frames[1].to_world(np.c_[-0.15 * (1 - d), 0.0 * d, 0.1 * (1 - d)])
    X = (1 - w)[:, None] * p1 + w[:, None] * p2
    if noise:
        assert rng is not None
        X = X + rng.normal(0.0, noise, X.shape)
    return Demonstration(positions=X, frames=frames)


@pytest.fixture
def demos() -> list[Demonstration]:
    rng = np.random.default_rng(7)
    return [_demo(_random_frames(rng), T=int(rng.integers(100, 140))) for _ in range(5)]


@pytest.mark.parametrize(
    ("n_components", "init", "reg"),
    [(6, "kbins", 1e-6), (3, "kbins", 1e-4), (8, "kmeans", 1e-6), (6, "kmeans", 1e-8)],
)
def test_em_loglik_never_decreases(
    demos: list[Demonstration], n_components: int, init: str, reg: float
) -> None:
    model = TPGMM(n_components=n_components, init=init, reg=reg, tol=0.0, max_iter=60, seed=3).fit(
        demos
    )  # type: ignore[arg-type]
    history = model.loglik_history
    assert history.shape == (model.diagnostics.n_iter + 1,)
    assert model.diagnostics.n_iter >= 10
    assert np.all(np.isfinite(history))
    steps = np.diff(history)
    assert np.all(steps >= -1e-9 * np.abs(history[1:])), steps.min()
    assert history[-1] > history[0]


def test_em_stops_at_tolerance_or_cap(demos: list[Demonstration]) -> None:
    loose = TPGMM(tol=1e-2, max_iter=500).fit(demos).diagnostics
    assert loose.converged and loose.n_iter < 500
    capped = TPGMM(tol=0.0, max_iter=4).fit(demos).diagnostics
    assert not capped.converged and capped.n_iter == 4


def test_product_of_two_gaussians_closed_form() -> None:
    # 1-D closed form.
    mean, cov = product_of_gaussians(np.array([[1.0], [3.0]]), np.array([[[4.0]], [[1.0]]]))
    assert mean[0] == pytest.approx((1.0 * 1.0 + 3.0 * 4.0) / 5.0)
    assert cov[0, 0] == pytest.approx(4.0 * 1.0 / 5.0)
    # D-D: the product of the two densities is proportional to N(mean, cov).
    rng = np.random.default_rng(0)
    D = 4
    means = rng.normal(size=(2, D))
    factors = rng.normal(size=(2, D, D))
    covs = factors @ np.swapaxes(factors, -1, -2) + 0.5 * np.eye(D)
    mean, cov = product_of_gaussians(means, covs)
    P1, P2 = np.linalg.inv(covs[0]), np.linalg.inv(covs[1])
    np.testing.assert_allclose(cov, np.linalg.inv(P1 + P2), rtol=1e-10)
    np.testing.assert_allclose(mean, cov @ (P1 @ means[0] + P2 @ means[1]), rtol=1e-10)
    x = rng.normal(size=(20, D))
    log_ratio = (
        multivariate_normal(means[0], covs[0]).logpdf(x)
        + multivariate_normal(means[1], covs[1]).logpdf(x)
        - multivariate_normal(mean, cov).logpdf(x)
    )
    np.testing.assert_allclose(log_ratio, log_ratio[0], atol=1e-9)


def test_gmr_one_component_is_gaussian_conditioning() -> None:
    rng = np.random.default_rng(1)
    F = rng.normal(size=(4, 4))
    cov = F @ F.T + np.eye(4)
    mu = rng.normal(size=4)
    s = np.linspace(-1.0, 1.0, 7)
    mean, out_cov = gaussian_mixture_regression(np.ones(1), mu[None], cov[None], s)
    expected_mean = mu[1:] + np.outer(s - mu[0], cov[1:, 0] / cov[0, 0])
    np.testing.assert_allclose(mean, expected_mean, atol=1e-12)
    expected_cov = cov[1:, 1:] - np.outer(cov[1:, 0], cov[0, 1:]) / cov[0, 0]
    np.testing.assert_allclose(out_cov, np.broadcast_to(expected_cov, (7, 3, 3)), atol=1e-12)


def test_task_parameters_blockdiag() -> None:
    frame = Frame(Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix(), [1.0, 2.0, 3.0])
    A, b = task_parameters([frame])
    assert A.shape == (1, 4, 4) and b.shape == (1, 4)
    assert A[0, 0, 0] == 1.0 and np.all(A[0, 0, 1:] == 0) and np.all(A[0, 1:, 0] == 0)
    np.testing.assert_array_equal(A[0, 1:, 1:], frame.A)
    np.testing.assert_array_equal(b[0], [0.0, 1.0, 2.0, 3.0])


def test_gmr_at_training_frames_reproduces_demo_mean() -> None:
    rng = np.random.default_rng(11)
    frames = _random_frames(rng)
    demos = [_demo(frames, T=150, noise=0.002, rng=rng) for _ in range(6)]
    model = TPGMM(n_components=8).fit(demos)
    out = model.generate(frames)
    target = np.mean([d.positions for d in demos], axis=0)
    err = np.linalg.norm(out.positions - target, axis=1)
    extent = float(np.ptp(target, axis=0).max())
    assert err.max() < 0.05 * extent, (err.max(), extent)
    assert err.mean() < 0.015 * extent, (err.mean(), extent)


def test_per_frame_reproduction_hits_each_training_situations_endpoints(
    demos: list[Demonstration],
) -> None:
    # Start and end are each held by one frame; TP-GMR (per-frame GMR, then product) gets them.
    model = TPGMM(n_components=6, reproduction="per-frame").fit(demos)
    for demo in demos:
        out = model.generate(demo.frames, n_steps=len(demo))
        assert np.linalg.norm(out.positions[0] - demo.positions[0]) < 0.01
        assert np.linalg.norm(out.positions[-1] - demo.positions[-1]) < 0.01


def test_output_shape_covariances_and_time(demos: list[Demonstration]) -> None:
    model = TPGMM().fit(demos)
    out = model.generate(_random_frames(np.random.default_rng(5)))
    assert isinstance(out, Trajectory)
    assert len(out) == model.default_n_steps == round(np.mean([len(d) for d in demos]))
    assert out.covariances is not None and out.covariances.shape == (len(out), 3, 3)
    np.testing.assert_allclose(out.covariances, np.swapaxes(out.covariances, 1, 2), atol=1e-15)
    assert np.linalg.eigvalsh(out.covariances).min() > 0
    assert out.time is None
    assert len(model.generate(demos[0].frames, n_steps=37)) == 37
    timed = [Demonstration(d.positions, d.frames, time=np.linspace(0, 2.0, len(d))) for d in demos]
    out = TPGMM().fit(timed).generate(demos[0].frames)
    assert out.time is not None and out.time[-1] == pytest.approx(2.0)


@pytest.mark.parametrize("reproduction", ["joint", "per-frame"])
def test_frame_invariance_under_global_rigid_transform(
    demos: list[Demonstration], reproduction: str
) -> None:
    G = Frame(Rotation.from_rotvec([0.3, -0.7, 1.1]).as_matrix(), [0.4, -1.0, 0.25])
    moved = [
        Demonstration(G.to_world(d.positions), [G.compose(f) for f in d.frames]) for d in demos
    ]
    new_frames = _random_frames(np.random.default_rng(2))
    out = TPGMM(reproduction=reproduction).fit(demos).generate(new_frames)  # type: ignore[arg-type]
    out_moved = (
        TPGMM(reproduction=reproduction)
        .fit(moved)
        .generate(  # type: ignore[arg-type]
            [G.compose(f) for f in new_frames]
        )
    )
    np.testing.assert_allclose(out_moved.positions, G.to_world(out.positions), atol=1e-9)
    assert out.covariances is not None and out_moved.covariances is not None
    rotated = G.A @ out.covariances @ G.A.T
    np.testing.assert_allclose(out_moved.covariances, rotated, atol=1e-12)


@pytest.mark.parametrize("init", ["kbins", "kmeans"])
def test_same_seed_same_model(demos: list[Demonstration], init: str) -> None:
    a = TPGMM(init=init, seed=4).fit(demos)  # type: ignore[arg-type]
    b = TPGMM(init=init, seed=4).fit(demos)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.priors, b.priors)
    np.testing.assert_array_equal(a.means, b.means)
    np.testing.assert_array_equal(a.covariances, b.covariances)
    np.testing.assert_array_equal(a.loglik_history, b.loglik_history)


def test_kmeans_seed_changes_initialisation(demos: list[Demonstration]) -> None:
    starts = {
        float(TPGMM(init="kmeans", seed=s, max_iter=0).fit(demos).loglik_history[0])
        for s in range(5)
    }
    assert len(starts) > 1


def test_more_components_than_points_raises() -> None:
    rng = np.random.default_rng(0)
    short = [_demo(_random_frames(rng), T=5) for _ in range(3)]
    with pytest.raises(FitError, match="n_components=6 exceeds"):
        TPGMM(n_components=6).fit(short)
    TPGMM(n_components=5).fit(short)


def test_singular_data_is_regularised_never_nan() -> None:
    frames = [Frame.identity(), Frame(np.eye(3), [0.5, 0.0, 0.0])]
    line = np.c_[np.linspace(0.0, 0.5, 50), np.zeros(50), np.zeros(50)]
    demos = [Demonstration(line, frames) for _ in range(3)]  # identical, collinear: rank-1 data
    model = TPGMM(n_components=6).fit(demos)
    assert np.all(np.isfinite(model.covariances)) and np.all(np.isfinite(model.loglik_history))
    assert np.linalg.eigvalsh(model.covariances).min() >= 0.99 * model.reg
    out = model.generate(frames)
    assert np.all(np.isfinite(out.positions)) and out.covariances is not None
    assert np.all(np.isfinite(out.covariances))
    np.testing.assert_allclose(out.positions, line, atol=1e-3)


def test_demos_without_frames_raise(demos: list[Demonstration]) -> None:
    traj = Trajectory(positions=demos[0].positions)
    with pytest.raises(InvalidDemonstrationError, match="without task frames"):
        TPGMM().fit([demos[0], traj])  # type: ignore[list-item]
    with pytest.raises(FitError, match="at least one"):
        TPGMM().fit([])


def test_wrong_frame_count_raises(demos: list[Demonstration]) -> None:
    three = Demonstration(demos[0].positions, [*demos[0].frames, Frame.identity()])
    with pytest.raises(InvalidDemonstrationError, match="n_frames=2"):
        TPGMM().fit([demos[1], three])
    model = TPGMM().fit(demos)
    with pytest.raises(InvalidDemonstrationError, match="exactly 2"):
        model.generate(demos[0].frames[:1])
    TPGMM(n_frames=3).fit([three]).generate(three.frames)


def test_not_fitted_and_bad_parameters() -> None:
    with pytest.raises(NotFittedError):
        TPGMM().generate([Frame.identity(), Frame.identity()])
    with pytest.raises(FitError, match="reg"):
        TPGMM(reg=0.0)
    with pytest.raises(FitError, match="n_components"):
        TPGMM(n_components=0)
    with pytest.raises(FitError, match="reproduction"):
        TPGMM(reproduction="mean")  # type: ignore[arg-type]
    with pytest.raises(FitError, match="orientation"):
        TPGMM(orientation="frame-weighted")  # type: ignore[arg-type]
    with pytest.raises(FitError, match="init"):
        TPGMM(init="random")  # type: ignore[arg-type]


def test_orientations_follow_the_slerp_rule_of_the_nearest_demo() -> None:
    from fwmg.orientation import slerp_orientations
    from fwmg.progress import progress_index
    from fwmg.synthetic import make_synthetic_demos, sample_situation

    demos = make_synthetic_demos(3, np.random.default_rng(2), n_points=60)
    frames = sample_situation(np.random.default_rng(3))
    out = TPGMM().fit(demos).generate(frames)
    assert out.orientations is not None and out.orientations.shape == (len(out), 4)
    nearest = min(demos, key=lambda d: situation_distance(d.frames, frames, 0.1))
    assert nearest.orientations is not None
    expected = slerp_orientations(
        nearest.orientations, nearest.frames, frames, progress_index(out.positions)
    )
    np.testing.assert_allclose(np.abs(np.sum(out.orientations * expected, axis=1)), 1.0, atol=1e-12)
    assert TPGMM(orientation=None).fit(demos).generate(frames).orientations is None
    plain = [Demonstration(d.positions, d.frames) for d in demos]
    assert TPGMM().fit(plain).generate(frames).orientations is None
