"""K-means phase segmentation of several demonstrations at once.

The samples of all demonstrations are pooled as feature rows
``[w * (tau - 1/2) / sqrt(1/12), z]`` where ``tau`` in [0, 1] is the time
fraction of the sample within its demonstration (standardised, weighted by
``w = time_weight``) and ``z`` are the 6 normalised position/force channels
(:class:`learning.data.ChannelScaler`). scikit-learn's ``KMeans`` clusters
them; clusters are ranked by their mean time fraction, so cluster ``k`` is
phase ``k`` in every demonstration.

Raw labels flicker where clusters meet. Each demonstration's label sequence
is replaced by the *closest* sequence of the form ``0..0 1..1 .. K-1..K-1``
with every phase present (fewest changed labels, found by dynamic
programming in O(n K)). That guarantees K contiguous, non-empty phases in
the same order in every demonstration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits  # pyright: ignore[reportMissingTypeStubs]

from learning._jit import njit
from learning.errors import InvalidConfig, NotEnoughSamples

__all__ = ["Segmentation", "segment_phases"]

_TAU_STD = float(np.sqrt(1.0 / 12.0))  # std of a uniform time fraction


@dataclass(frozen=True, kw_only=True, eq=False)
class Segmentation:
    """Phases shared by all demonstrations.

    Attributes:
        bounds: per demonstration, (K+1,) int64 sample indices; phase ``k``
            is samples ``bounds[k]:bounds[k+1]``, ``bounds[0] = 0``,
            ``bounds[K] = n``, strictly increasing.
        durations: (D, K) phase durations [s]; phase k runs from
            ``t[bounds[k]]`` to ``t[bounds[k+1]]`` (``t[-1]`` for the last).
        relabelled: fraction of samples whose K-means label was changed to
            make the phases contiguous.
    """

    bounds: list[NDArray[np.int64]]
    durations: NDArray[np.float64]
    relabelled: float

    @property
    def phases(self) -> int:
        """Number of phases K."""
        return int(self.durations.shape[1])


@njit(nogil=True, cache=True)
def _monotone_labels(labels: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Closest ``0..0 1..1 .. k-1`` sequence (every phase non-empty) to ``labels``.

    ``cost[i, p]`` = fewest disagreements of samples ``0..i`` when sample ``i``
    is in phase ``p``; from phase ``p`` the next sample stays or moves to ``p+1``.
    """
    n = labels.shape[0]
    big = n + 1
    cost = np.full(k, big, np.int64)
    cost[0] = 0 if labels[0] == 0 else 1
    stay = np.zeros((n, k), np.bool_)
    for i in range(1, n):
        for p in range(min(i, k - 1), -1, -1):  # descending: cost[p-1] still from i-1
            c_stay = cost[p]
            c_move = cost[p - 1] if p > 0 else big
            miss = 0 if labels[i] == p else 1
            if c_stay <= c_move:
                cost[p] = c_stay + miss
                stay[i, p] = True
            else:
                cost[p] = c_move + miss
    out = np.empty(n, np.int64)
    p = k - 1
    for i in range(n - 1, -1, -1):
        out[i] = p
        if i > 0 and not stay[i, p]:
            p -= 1
    return out


def segment_phases(
    times: Sequence[NDArray[np.float64]],
    signals: Sequence[NDArray[np.float64]],
    *,
    phases: int = 10,
    time_weight: float = 2.0,
    seed: int = 0,
) -> Segmentation:
    """Split every demonstration into the same ordered sequence of phases.

    Args:
        times: per demonstration, (n_i,) sample times [s], increasing.
        signals: per demonstration, (n_i, c) normalised channels
            (dimensionless, comparable spread).
        phases: number of K-means clusters = phases K (>= 1).
        time_weight: weight of the standardised time fraction feature.
        seed: K-means random state.

    Raises:
        InvalidConfig: ``phases < 1`` or ``time_weight < 0``.
        NotEnoughSamples: a demonstration has fewer than K samples.
    """
    if isinstance(phases, bool) or int(phases) != phases or phases < 1:
        raise InvalidConfig(f"phases (clusters) must be a whole number >= 1, got {phases!r}")
    if not (time_weight >= 0 and np.isfinite(time_weight)):
        raise InvalidConfig(f"time_weight must be a finite number >= 0, got {time_weight!r}")
    for d, t in enumerate(times):
        if t.shape[0] < phases:
            raise NotEnoughSamples(
                f"demonstration {d} has {t.shape[0]} samples, fewer than the {phases} "
                "phases requested; use fewer clusters or longer demonstrations"
            )
    feats: list[NDArray[np.float64]] = []
    for t, z in zip(times, signals, strict=True):
        tau = (t - t[0]) / (t[-1] - t[0])
        feats.append(np.column_stack([time_weight * (tau - 0.5) / _TAU_STD, z]))
    pooled = np.vstack(feats)
    from sklearn.cluster import KMeans  # pyright: ignore[reportMissingTypeStubs]

    # one thread: OpenMP/BLAS thread pools cost seconds of spinning on small
    # problems on shared 2-core machines (measured 4.5 s vs 0.07 s for 6k samples)
    with threadpool_limits(limits=1):
        kmeans: Any = KMeans  # untyped: sklearn's annotations say n_init is a str
        km = kmeans(n_clusters=phases, n_init=3, random_state=seed)
        km.fit(pooled)
    raw: NDArray[np.int64] = np.asarray(km.labels_, dtype=np.int64)
    # rank clusters by mean time fraction -> phase index
    mean_tau = np.bincount(raw, weights=pooled[:, 0], minlength=phases) / np.maximum(
        np.bincount(raw, minlength=phases), 1
    )
    rank = np.empty(phases, np.int64)
    rank[np.argsort(mean_tau, kind="stable")] = np.arange(phases)
    bounds: list[NDArray[np.int64]] = []
    durations = np.empty((len(feats), phases))
    changed = 0
    start = 0
    for d, t in enumerate(times):
        n = t.shape[0]
        lab = rank[raw[start : start + n]]
        start += n
        mono = _monotone_labels(lab, phases)
        changed += int(np.count_nonzero(mono != lab))
        b = np.searchsorted(mono, np.arange(phases + 1), side="left").astype(np.int64)
        bounds.append(b)
        edge_t = np.append(t[b[:-1]], t[-1])
        durations[d] = np.diff(edge_t)
    return Segmentation(bounds=bounds, durations=durations, relabelled=changed / pooled.shape[0])
