"""The compiled EM iterations of TP-GMM against the array-form reference
(tests/tpgmm_em_reference.py), and the failures they report."""

from __future__ import annotations

import numpy as np
import pytest

from fwmg import Demonstration, FitError, Frame
from fwmg.baselines import tpgmm_em
from fwmg.baselines.tpgmm_em import _em_iterations, _m_step, fit_em, local_data
from tests.baseline_data import pick_place_demos
from tests.tpgmm_em_reference import fit_em_reference, m_step, outer_products


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    # Two frames, as the tasks' transport segments: the source and the target.
    found, _ = pick_place_demos(np.random.default_rng(11), 6)
    return [Demonstration(d.positions, d.frames[1:]) for d in found]


@pytest.mark.parametrize(
    ("n_components", "reg", "init", "n_demos"),
    [(3, 1e-2, "kbins", 2), (6, 1e-4, "kbins", 6), (10, 1e-6, "kbins", 4), (5, 1e-5, "kmeans", 6)],
)
def test_compiled_em_matches_the_array_form(
    demos: list[Demonstration], n_components: int, reg: float, init: str, n_demos: int
) -> None:
    train = demos[:n_demos]
    priors, means, covs, diagnostics = fit_em(train, n_components, reg, init, 3, 300, 1e-4)
    ref_priors, ref_means, ref_covs, ref_history = fit_em_reference(
        train, n_components, reg, init, 3, 300, 1e-4
    )
    assert diagnostics.n_iter == len(ref_history) - 1
    np.testing.assert_allclose(diagnostics.loglik_history, ref_history, rtol=1e-10)
    np.testing.assert_allclose(priors, ref_priors, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(means, ref_means, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(covs, ref_covs, rtol=1e-8, atol=1e-12)


def test_m_step_keeps_a_component_without_data(demos: list[Demonstration]) -> None:
    X = local_data(demos[:3])
    X = X - X.mean(axis=1, keepdims=True)
    K, (F, N, D) = 4, X.shape
    rng = np.random.default_rng(0)
    resp = rng.uniform(size=(K, N))
    resp[2] = 0.0  # nobody's: keeps its previous Gaussians, prior 0
    resp /= resp.sum(axis=0)
    previous = (rng.normal(size=(K, F, D)), np.broadcast_to(np.eye(D), (K, F, D, D)).copy())
    priors, means, covs = np.zeros(K), previous[0].copy(), previous[1].copy()
    dead = _m_step(np.ascontiguousarray(np.swapaxes(X, 1, 2)), resp, 1e-4, priors, means, covs)
    ref_priors, ref_means, ref_covs = m_step(X, outer_products(X), resp, previous, 1e-4)
    assert dead == 1 and priors[2] == 0.0
    np.testing.assert_array_equal(means[2], previous[0][2])
    np.testing.assert_array_equal(covs[2], previous[1][2])
    np.testing.assert_allclose(priors, ref_priors, rtol=1e-12)
    np.testing.assert_allclose(means, ref_means, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(covs, ref_covs, rtol=1e-9, atol=1e-12)


def test_an_initialisation_without_data_for_a_component_raises(
    demos: list[Demonstration], monkeypatch: pytest.MonkeyPatch
) -> None:
    def one_empty(*args: object) -> np.ndarray:
        X = args[1]
        assert isinstance(X, np.ndarray)
        resp = np.zeros((3, X.shape[1]))
        resp[0, ::2] = 1.0
        resp[1, 1::2] = 1.0
        return resp

    monkeypatch.setattr(tpgmm_em, "initial_responsibilities", one_empty)
    with pytest.raises(FitError, match="left 1 of 3 components without data"):
        fit_em(demos[:2], 3, 1e-4, "kmeans", 0, 50, 1e-4)


def test_a_covariance_that_is_not_positive_definite_raises() -> None:
    frames = [Frame.identity(), Frame(np.eye(3), [0.5, 0.0, 0.0])]
    line = np.c_[np.linspace(0.0, 0.5, 40), np.zeros(40), np.zeros(40)]  # no spread in y, z
    with pytest.raises(FitError, match="not positive definite"):
        fit_em([Demonstration(line, frames)] * 2, 2, 0.0, "kbins", 0, 10, 1e-4)
    fit_em([Demonstration(line, frames)] * 2, 2, 1e-8, "kbins", 0, 10, 1e-4)
    Xt = np.zeros((1, 2, 5))
    status = _em_iterations(Xt, np.ones((1, 5)), 0.0, 10, 1e-4)[4]
    assert status == tpgmm_em._NOT_POSITIVE_DEFINITE


def test_no_iterations_and_a_long_history(demos: list[Demonstration]) -> None:
    """``max_iter=0`` is the initialisation's model; a run longer than the first history buffer
    grows it (``tol=-inf``: every iteration runs), and neither differs from the array form."""
    for max_iter in (0, 600):
        _, means, _, diagnostics = fit_em(demos[:3], 4, 1e-6, "kbins", 0, max_iter, -np.inf)
        _, ref_means, _, ref_history = fit_em_reference(
            demos[:3], 4, 1e-6, "kbins", 0, max_iter, -np.inf
        )
        assert diagnostics.n_iter == max_iter == len(ref_history) - 1
        np.testing.assert_allclose(diagnostics.loglik_history, ref_history, rtol=1e-9)
        np.testing.assert_allclose(means, ref_means, rtol=1e-8, atol=1e-10)


def test_a_point_no_component_explains_gets_nan_responsibilities() -> None:
    log_lik = np.array([[-np.inf, 0.0], [-np.inf, 1.0]])
    resp = np.empty_like(log_lik)
    evidence = tpgmm_em._log_evidence(log_lik, resp)
    assert evidence == -np.inf
    assert np.all(np.isnan(resp[:, 0]))
    np.testing.assert_allclose(resp[:, 1], [1 / (1 + np.e), np.e / (1 + np.e)])
