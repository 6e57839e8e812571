r"""Task-parameterised GMM (TP-GMM) and its retrieval at a new situation.

After Calinon, "A tutorial on task-parameterized movement learning and
retrieval" (Intelligent Service Robotics, 2016). Every aligned sample
``[t, x, y, z, Fx, Fy, Fz]`` is seen from each of :math:`P` frames
(time as is, position and force in the frame's axes). One mixture has
shared weights :math:`\pi_k` and responsibilities, and per-frame Gaussians
:math:`\mathcal{N}(\mu_k^{(j)}, \Sigma_k^{(j)})`; EM maximises

.. math::

    \sum_n \log \sum_k \pi_k \prod_{j=1}^{P}
        \mathcal{N}\big(X_n^{(j)}; \mu_k^{(j)}, \Sigma_k^{(j)}\big).

At a new situation with frames :math:`(A_j, b_j)`, :math:`A_j =
\mathrm{blockdiag}(1, R_j, R_j)`, :math:`b_j = [0, o_j, 0]`, every Gaussian
is mapped to the base frame and the frames are multiplied:

.. math::

    \hat\Sigma_k = \Big(\sum_j (A_j\Sigma_k^{(j)}A_j^\top)^{-1}\Big)^{-1}, \quad
    \hat\mu_k = \hat\Sigma_k \sum_j (A_j\Sigma_k^{(j)}A_j^\top)^{-1}(A_j\mu_k^{(j)} + b_j),

giving a plain :class:`~learning.gmr.GaussianMixture` in the base frame for
GMR (:func:`~learning.gmr.condition`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits  # pyright: ignore[reportMissingTypeStubs]

from learning.errors import InvalidConfig, NotEnoughSamples
from learning.frames import Frame
from learning.gmr import GaussianMixture, fit_gmm

__all__ = ["TaskGMM", "fit_tp_gmm", "frame_maps", "gaussian_product"]

FloatArray = NDArray[np.float64]

#: EM stops when the mean log-likelihood per sample changes by less than this.
EM_TOL = 1e-3


@dataclass(frozen=True, kw_only=True, eq=False)
class TaskGMM:
    """A TP-GMM over ``[t, x, y, z, Fx, Fy, Fz]`` in SI units.

    Attributes:
        weights: (K,) shared mixing weights, sum 1.
        means: (P, K, 7) component means seen from each frame (time [s],
            position in the frame [m], force in the frame's axes [N]).
        covariances: (P, K, 7, 7) likewise.
    """

    weights: FloatArray
    means: FloatArray
    covariances: FloatArray

    @property
    def frames(self) -> int:
        """Number of frames P."""
        return int(self.means.shape[0])

    @property
    def components(self) -> int:
        """Number of components K."""
        return int(self.weights.shape[0])

    def in_base(self, frames: Sequence[Frame]) -> GaussianMixture:
        """The product over frames, mapped to the base frame (P frames in model order)."""
        if len(frames) != self.frames:
            raise InvalidConfig(f"need {self.frames} frames, got {len(frames)}")
        A, b = frame_maps(frames)
        means = np.einsum("pij,pkj->pki", A, self.means) + b[:, None, :]
        covs = np.matmul(np.matmul(A[:, None], self.covariances), A[:, None].transpose(0, 1, 3, 2))
        mu, cov = gaussian_product(means, covs)
        return GaussianMixture(weights=self.weights, means=mu, covariances=cov)


def frame_maps(frames: Sequence[Frame]) -> tuple[FloatArray, FloatArray]:
    """(P, 7, 7) ``A = blockdiag(1, R, R)`` and (P, 7) ``b = [0, o, 0]`` per frame."""
    P = len(frames)
    A = np.zeros((P, 7, 7))
    b = np.zeros((P, 7))
    A[:, 0, 0] = 1.0
    for j, f in enumerate(frames):
        A[j, 1:4, 1:4] = f.rotation
        A[j, 4:7, 4:7] = f.rotation
        b[j, 1:4] = f.origin
    return A, b


def gaussian_product(means: ArrayLike, covariances: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Product of P Gaussians per component (precision-weighted).

    Args:
        means: (P, K, D) means, all in one frame.
        covariances: (P, K, D, D) symmetric positive definite covariances.

    Returns:
        mean (K, D) and covariance (K, D, D) of the normalised product.
        With P = 1 the input is returned unchanged.

    The matrices are scaled by the square root of their mean diagonal per
    dimension before inverting (time [s²], position [m²] and force [N²]
    differ by many orders of magnitude); the product is invariant to it.
    """
    mu = np.asarray(means, dtype=np.float64)
    cov = np.asarray(covariances, dtype=np.float64)
    if mu.shape[0] == 1:
        return mu[0].copy(), cov[0].copy()
    s: FloatArray = np.sqrt(np.diagonal(cov, axis1=2, axis2=3).mean(axis=0))  # (K, D)
    scaled: FloatArray = cov / (s[None, :, :, None] * s[None, :, None, :])
    prec = np.asarray(np.linalg.inv(scaled), dtype=np.float64)  # (P, K, D, D)
    cov_hat = np.asarray(np.linalg.inv(prec.sum(axis=0)), dtype=np.float64)
    cov_hat = 0.5 * (cov_hat + cov_hat.transpose(0, 2, 1))
    rhs = np.einsum("pkij,pkj->ki", prec, mu / s[None])
    mean = np.einsum("kij,kj->ki", cov_hat, rhs) * s
    return mean, cov_hat * s[:, :, None] * s[:, None, :]


def _log_gauss(z: FloatArray, zz: FloatArray, mean: FloatArray, cov: FloatArray) -> FloatArray:
    """(P, N, D) data with outer products ``zz`` (P, N, D * D), (P, K, D) means,
    (P, K, D, D) covariances -> (P, K, N) log densities.

    ``(z - mu)^T Λ (z - mu) = <z z^T, Λ> - 2 z^T Λ mu + mu^T Λ mu``: two matrix
    products per frame over all K (standardised data: no harmful cancellation).
    """
    P, K, D = mean.shape
    chol = np.linalg.cholesky(cov)
    logdet = 2.0 * np.log(np.diagonal(chol, axis1=2, axis2=3)).sum(axis=2)  # (P, K)
    prec = np.linalg.inv(cov)
    prec = 0.5 * (prec + prec.transpose(0, 1, 3, 2))
    lm = np.einsum("pkde,pke->pkd", prec, mean)  # (P, K, D)
    quad = np.matmul(prec.reshape(P, K, D * D), zz.transpose(0, 2, 1))  # (P, K, N)
    quad -= 2.0 * np.matmul(lm, z.transpose(0, 2, 1))
    quad += np.einsum("pkd,pkd->pk", lm, mean)[:, :, None]
    return -0.5 * (quad + logdet[:, :, None] + D * np.log(2.0 * np.pi))


def _m_step(
    z: FloatArray, zz: FloatArray, resp: FloatArray, reg_covar: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Weights (K,), means (P, K, D), covariances (P, K, D, D) from (N, K)
    responsibilities; ``zz`` (P, N, D * D) are the samples' outer products
    (the data are standardised, so ``E[z z^T] - mu mu^T`` loses no precision
    that ``reg_covar`` would not swamp)."""
    P, _, D = z.shape
    nk = resp.sum(axis=0) + 10 * np.finfo(np.float64).eps
    rt = resp.T / nk[:, None]  # (K, N)
    means = np.matmul(rt, z)  # (P, K, D)
    second = np.matmul(rt, zz).reshape(P, -1, D, D)
    covs = second - means[:, :, :, None] * means[:, :, None, :]
    covs = 0.5 * (covs + covs.transpose(0, 1, 3, 2)) + reg_covar * np.eye(D)
    return nk / nk.sum(), means, covs


def _initial_resp(z: FloatArray, k: int, labels: ArrayLike | None, seed: int) -> FloatArray:
    """(N, K) one-hot responsibilities from labels, or seeded k-means on all frames' columns."""
    n = z.shape[1]
    if labels is None:
        stacked = np.concatenate(list(z), axis=1)
        from sklearn.cluster import KMeans  # pyright: ignore[reportMissingTypeStubs]

        kmeans: Any = KMeans  # untyped: its stubs mistype n_init
        lab = np.asarray(kmeans(n_clusters=k, n_init=1, random_state=seed).fit(stacked).labels_)
    else:
        lab = np.asarray(labels).astype(np.int64)
        ok = lab.shape == (n,) and lab.min() >= 0 and lab.max() < k
        if not ok or np.any(np.bincount(lab, minlength=k) == 0):
            raise InvalidConfig(
                f"init_labels must give each of the {n} samples a component "
                f"in 0..{k - 1}, every component at least once"
            )
    resp = np.zeros((n, k))
    resp[np.arange(n), lab] = 1.0
    return resp


def fit_tp_gmm(
    X: ArrayLike,
    *,
    components: int = 12,
    reg_covar: float = 1e-4,
    seed: int = 0,
    max_iter: int = 200,
    init_labels: ArrayLike | None = None,
) -> TaskGMM:
    """TP-GMM EM with shared responsibilities (product of per-frame likelihoods).

    Args:
        X: (P, N, D) the same N samples seen from each of P frames.
        components, reg_covar, seed, max_iter, init_labels: as in
            :func:`~learning.gmr.fit_gmm` (``reg_covar`` in units of each
            frame's standardised columns).

    With P = 1 this is the plain GMM, and :func:`~learning.gmr.fit_gmm` fits it.

    Raises:
        NotEnoughSamples, InvalidConfig: as :func:`~learning.gmr.fit_gmm`.
    """
    data = np.asarray(X, dtype=np.float64)
    if data.ndim != 3 or data.shape[0] < 1:
        raise InvalidConfig(f"TP-GMM data must have shape (P, N, D), got {data.shape}")
    if data.shape[0] == 1:
        g = fit_gmm(data[0], components=components, reg_covar=reg_covar, seed=seed,
                    max_iter=max_iter, init_labels=init_labels)  # fmt: skip
        return TaskGMM(weights=g.weights, means=g.means[None], covariances=g.covariances[None])
    if isinstance(components, bool) or int(components) != components or components < 1:
        raise InvalidConfig(f"components must be a whole number >= 1, got {components!r}")
    if not (reg_covar > 0 and np.isfinite(reg_covar)):
        raise InvalidConfig(f"reg_covar must be a positive finite number, got {reg_covar!r}")
    if data.shape[1] < components:
        raise NotEnoughSamples(
            f"a {components}-component GMM needs at least {components} samples, "
            f"got {data.shape[1]}; use fewer components"
        )
    centre = data.mean(axis=1, keepdims=True)
    scale = data.std(axis=1, keepdims=True)
    scale[scale <= 0] = 1.0
    z = (data - centre) / scale
    resp = _initial_resp(z, components, init_labels, seed)
    zz = (z[:, :, :, None] * z[:, :, None, :]).reshape(z.shape[0], z.shape[1], -1)
    with threadpool_limits(limits=1):  # many small products: threads only add overhead
        weights, means, covs = _m_step(z, zz, resp, reg_covar)
        last = -np.inf
        for _ in range(max_iter):
            logp = np.log(weights)[:, None] + _log_gauss(z, zz, means, covs).sum(axis=0)  # (K, N)
            top = logp.max(axis=0)
            norm = top + np.log(np.exp(logp - top).sum(axis=0))
            resp = np.exp(logp - norm).T
            weights, means, covs = _m_step(z, zz, resp, reg_covar)
            ll = float(norm.mean())
            if abs(ll - last) < EM_TOL:
                break
            last = ll
    s = scale[:, 0]  # (P, D)
    c = centre[:, 0]
    covs = covs * s[:, None, :, None] * s[:, None, None, :]
    return TaskGMM(
        weights=weights,
        means=means * s[:, None] + c[:, None],
        covariances=0.5 * (covs + covs.transpose(0, 1, 3, 2)),
    )
