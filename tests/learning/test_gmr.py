"""GMM fit and GMR: a known linear-Gaussian case, and agreement with the gmr library."""

from __future__ import annotations

import numpy as np
import pytest

from learning import GaussianMixture, InvalidConfig, NotEnoughSamples, condition, fit_gmm

gmr = pytest.importorskip("gmr")


def _random_gmm(rng: np.random.Generator, k: int, dim: int) -> GaussianMixture:
    weights = rng.uniform(0.2, 1.0, k)
    means = rng.normal(size=(k, dim)) * np.array([2.0, *([0.1] * (dim - 1))])
    covs = np.empty((k, dim, dim))
    for c in range(k):
        m = rng.normal(size=(dim, dim)) * 0.3
        covs[c] = m @ m.T + 0.05 * np.eye(dim)
    return GaussianMixture(weights=weights / weights.sum(), means=means, covariances=covs)


def test_recovers_linear_gaussian_relation() -> None:
    """y = A t + b + e, e ~ N(0, S): the conditional is N(A t + b, S) for any t."""
    rng = np.random.default_rng(0)
    A = np.array([0.02, -0.01, 0.05, 1.0, -2.0, 0.5])
    b = np.array([0.5, 0.0, 0.1, 0.0, 1.0, -3.0])
    L = np.diag([1e-3, 2e-3, 1e-3, 0.2, 0.1, 0.3])
    L[3, 0] = 0.05
    S = L @ L.T
    t = rng.uniform(0, 2, 20000)
    X = np.column_stack([t, t[:, None] * A + b + rng.normal(size=(t.size, 6)) @ L.T])
    sd = np.sqrt(np.diag(S))
    for k, tol in ((1, 0.03), (3, 0.1)):  # 3 components split the samples between them
        g = fit_gmm(X, components=k, reg_covar=1e-6)
        tq = np.linspace(0.2, 1.8, 9)
        mean, cov = condition(g, tq)
        assert cov is not None
        assert np.all(np.abs(mean - (tq[:, None] * A + b)) <= tol * sd)
        assert np.all(np.abs(cov - S) <= tol * np.outer(sd, sd))  # sampling error ~ sd²/sqrt(N)


@pytest.mark.parametrize(("k", "dim"), [(1, 4), (5, 7), (12, 7)])
def test_matches_gmr_library(k: int, dim: int) -> None:
    rng = np.random.default_rng(k)
    g = _random_gmm(rng, k, dim)
    ref = gmr.GMM(n_components=k, priors=g.weights, means=g.means, covariances=g.covariances)
    tq = np.linspace(-4.0, 4.0, 37)
    mean, cov = condition(g, tq)
    assert cov is not None
    for q, x in enumerate(tq):
        mvn = ref.condition([0], [x]).to_mvn()
        np.testing.assert_allclose(mean[q], mvn.mean, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(cov[q], mvn.covariance, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(mean, ref.predict([0], tq[:, None]), rtol=1e-9, atol=1e-9)
    means_only, none = condition(g, tq, covariance=False)
    assert none is None
    np.testing.assert_allclose(means_only, mean, rtol=1e-12, atol=1e-12)


def test_far_queries_stay_finite() -> None:
    g = _random_gmm(np.random.default_rng(9), 4, 7)
    mean, cov = condition(g, [-1e4, 1e4])
    assert np.all(np.isfinite(mean)) and cov is not None and np.all(np.isfinite(cov))


def test_fit_returns_si_units_and_rejects_bad_input() -> None:
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(0, 5, 3000), rng.normal(0.3, 1e-3, 3000)])
    g = fit_gmm(X, components=2)
    assert np.all(np.abs(g.means[:, 1] - 0.3) < 1e-3)
    assert np.all(g.covariances[:, 1, 1] < 1e-5)  # variance in m², not standardised
    assert g.weights.sum() == pytest.approx(1.0)
    with pytest.raises(NotEnoughSamples, match="at least 12 samples"):
        fit_gmm(X[:5], components=12)
    with pytest.raises(InvalidConfig, match="reg_covar"):
        fit_gmm(X, reg_covar=0.0)


def test_fit_from_initial_labels() -> None:
    rng = np.random.default_rng(4)
    t = np.linspace(0, 3, 3000)
    X = np.column_stack([t, np.where(t < 1.5, t, 3 - t) + rng.normal(0, 0.01, t.size)])
    labels = (t >= 1.5).astype(int)
    g = fit_gmm(X, components=2, init_labels=labels)
    mean, _ = condition(g, [0.5, 2.5], covariance=False)
    np.testing.assert_allclose(mean[:, 0], [0.5, 0.5], atol=0.02)
    with pytest.raises(InvalidConfig, match="init_labels"):
        fit_gmm(X, components=3, init_labels=labels)  # component 2 never used
