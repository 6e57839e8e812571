r"""Gaussian mixture model of the aligned data and Gaussian mixture regression.

The joint samples are ``[t, x, y, z, Fx, Fy, Fz]`` (time [s], position [m],
force [N]). :func:`fit_gmm` standardises each column (so EM and
``reg_covar`` see comparable scales), fits scikit-learn's
``GaussianMixture`` (full covariances, seeded k-means initialisation) and
returns the parameters converted back to SI units.

:func:`condition` is GMR: with input block :math:`I` (time) and output block
:math:`O`, component :math:`k` gives

.. math::

    h_k(t) = \frac{\pi_k \mathcal{N}(t; \mu_{k,I}, \Sigma_{k,II})}
                  {\sum_l \pi_l \mathcal{N}(t; \mu_{l,I}, \Sigma_{l,II})}, \quad
    \hat\mu_k(t) = \mu_{k,O} + \Sigma_{k,OI}\Sigma_{k,II}^{-1}(t - \mu_{k,I}),

    \mu(t) = \sum_k h_k \hat\mu_k, \quad
    \Sigma(t) = \sum_k h_k \left(\Sigma_{k,OO} - \Sigma_{k,OI}\Sigma_{k,II}^{-1}
                \Sigma_{k,IO} + (\hat\mu_k - \mu)(\hat\mu_k - \mu)^\top\right),

vectorised over all query times (einsum; responsibilities normalised with
the max shift of logsumexp, so queries far from every component stay finite).
It is the same distribution as ``gmr.GMM.condition(...).to_mvn()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from learning.errors import InvalidConfig, NotEnoughSamples

__all__ = ["GaussianMixture", "condition", "fit_gmm"]

FloatArray = NDArray[np.float64]


def _responsibilities(logp: FloatArray) -> FloatArray:
    """(q, K) log joint densities -> (q, K) rows normalised to 1, via the max
    shift of logsumexp (no overflow or 0/0 far from every component)."""
    e = np.exp(logp - logp.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


@dataclass(frozen=True, kw_only=True, eq=False)
class GaussianMixture:
    """Mixture parameters in the units of the data (SI).

    Attributes:
        weights: (K,) mixing weights, sum 1.
        means: (K, D) component means.
        covariances: (K, D, D) full covariances.
    """

    weights: FloatArray
    means: FloatArray
    covariances: FloatArray

    @property
    def components(self) -> int:
        """Number of components K."""
        return int(self.weights.shape[0])


def _init_from_labels(
    z: FloatArray, labels: ArrayLike, k: int, reg_covar: float
) -> dict[str, NDArray[Any]]:
    """scikit-learn ``weights_init``/``means_init``/``precisions_init`` from hard labels."""
    lab = np.asarray(labels).astype(np.int64)
    ok = lab.shape == (z.shape[0],) and lab.min() >= 0 and lab.max() < k
    counts = np.bincount(lab, minlength=k) if ok else np.zeros(k, np.int64)
    if not ok or np.any(counts == 0):
        raise InvalidConfig(
            f"init_labels must give each of the {z.shape[0]} samples a component "
            f"in 0..{k - 1}, every component at least once"
        )
    means = np.stack([z[lab == c].mean(axis=0) for c in range(k)])
    eye = reg_covar * np.eye(z.shape[1])
    covs = np.stack([np.atleast_2d(np.cov(z[lab == c].T, bias=True)) + eye for c in range(k)])
    return {
        "weights_init": counts / counts.sum(),
        "means_init": means,
        "precisions_init": np.linalg.inv(covs),
    }


def fit_gmm(
    X: ArrayLike,
    *,
    components: int = 12,
    reg_covar: float = 1e-4,
    seed: int = 0,
    max_iter: int = 200,
    init_labels: ArrayLike | None = None,
) -> GaussianMixture:
    """Fit a full-covariance GMM with EM.

    Args:
        X: (N, D) samples, any units per column.
        components: number of Gaussians K (the paper uses 12).
        reg_covar: added to the diagonal of every covariance, in units of the
            standardised data (variance 1 per column).
        seed: random state of the k-means initialisation.
        max_iter: EM iteration limit.
        init_labels: (N,) initial component of every sample (each of 0..K-1
            used); None for scikit-learn's seeded k-means initialisation.

    Raises:
        NotEnoughSamples: fewer samples than components.
        InvalidConfig: non-positive ``components`` or ``reg_covar``, bad labels.
    """
    data = np.asarray(X, dtype=np.float64)
    if isinstance(components, bool) or int(components) != components or components < 1:
        raise InvalidConfig(f"components must be a whole number >= 1, got {components!r}")
    if not (reg_covar > 0 and np.isfinite(reg_covar)):
        raise InvalidConfig(f"reg_covar must be a positive finite number, got {reg_covar!r}")
    if data.ndim != 2 or data.shape[0] < components:
        raise NotEnoughSamples(
            f"a {components}-component GMM needs at least {components} samples, "
            f"got {data.shape[0] if data.ndim == 2 else 0}; use fewer components"
        )
    centre = data.mean(axis=0)
    scale = data.std(axis=0)
    scale[scale <= 0] = 1.0
    z = (data - centre) / scale
    init = {} if init_labels is None else _init_from_labels(z, init_labels, components, reg_covar)
    # Imported here: scikit-learn takes about a second to import, and a process that
    # only predicts from a learned model (a sweep's worker) never fits one.
    from sklearn.mixture import GaussianMixture as _SkGMM  # pyright: ignore[reportMissingTypeStubs]
    from threadpoolctl import threadpool_limits  # pyright: ignore[reportMissingTypeStubs]

    mixture: Any = _SkGMM  # untyped: its annotations do not cover the *_init arrays
    gm: Any = mixture(
        n_components=components,
        covariance_type="full",
        reg_covar=reg_covar,
        max_iter=max_iter,
        init_params="kmeans",
        random_state=seed,
        **init,
    )
    # EM does many tiny 7x7 BLAS calls: threaded OpenBLAS/OpenMP only add
    # synchronisation (measured 5-10x slower on 2 cores), so use one thread.
    with threadpool_limits(limits=1):
        gm.fit(z)
    means = gm.means_ * scale + centre
    covs = gm.covariances_ * scale[None, :, None] * scale[None, None, :]
    covs = 0.5 * (covs + np.transpose(covs, (0, 2, 1)))
    return GaussianMixture(
        weights=np.asarray(gm.weights_, np.float64), means=means, covariances=covs
    )


def condition(
    gmm: GaussianMixture,
    x: ArrayLike,
    *,
    inputs: int = 1,
    covariance: bool = True,
) -> tuple[FloatArray, FloatArray | None]:
    """GMR: distribution of the outputs given the first ``inputs`` dimensions.

    Args:
        gmm: mixture over (D,) vectors whose first ``inputs`` entries are inputs.
        x: (q,) or (q, inputs) query inputs (e.g. times [s]).
        inputs: number of leading input dimensions.
        covariance: also return the conditional covariances.

    Returns:
        mean: (q, D - inputs) conditional means.
        cov: (q, D - inputs, D - inputs) conditional covariances, or None.
    """
    xq = np.asarray(x, dtype=np.float64).reshape(-1, inputs)
    mu_i = gmm.means[:, :inputs]  # (K, I)
    mu_o = gmm.means[:, inputs:]  # (K, O)
    s_ii = gmm.covariances[:, :inputs, :inputs]
    s_oi = gmm.covariances[:, inputs:, :inputs]
    s_oo = gmm.covariances[:, inputs:, inputs:]
    s_ii_inv = np.linalg.inv(s_ii)
    _, logdet = np.linalg.slogdet(s_ii)
    A = np.einsum("koi,kij->koj", s_oi, s_ii_inv)  # (K, O, I) regression coefficients
    diff = xq[:, None, :] - mu_i[None]  # (q, K, I)
    maha = np.einsum("qki,kij,qkj->qk", diff, s_ii_inv, diff)
    with np.errstate(divide="ignore"):
        log_w = np.log(gmm.weights)
    logp = log_w[None] - 0.5 * (maha + logdet[None] + inputs * np.log(2.0 * np.pi))
    h = _responsibilities(logp)  # (q, K)
    if not covariance:  # sum_k h_k (mu_k + A_k diff_k) as two (q, K) matrix products
        q, K = h.shape
        hd = (h[:, :, None] * diff).reshape(q, K * inputs)
        return h @ mu_o + hd @ A.transpose(0, 2, 1).reshape(K * inputs, -1), None
    mk = mu_o[None] + np.einsum("koi,qki->qko", A, diff)  # (q, K, O)
    mean = np.einsum("qk,qko->qo", h, mk)
    s_cond = s_oo - np.einsum("koi,kpi->kop", A, s_oi)  # (K, O, O)
    dev = mk - mean[:, None, :]
    n_out = s_cond.shape[1]
    cov = (h @ s_cond.reshape(s_cond.shape[0], n_out * n_out)).reshape(-1, n_out, n_out)
    cov += np.matmul((h[:, :, None] * dev).transpose(0, 2, 1), dev)  # (q, O, K) @ (q, K, O)
    return mean, cov
