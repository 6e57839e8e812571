"""SMMD-DTW: phase-wise multi-dimensional DTW of several demonstrations.

Slide Multiple Multi-Dimensional DTW (the paper, section I.4): every
demonstration is cut into the same K phases (:mod:`learning.segment`);
phase ``k`` of each demonstration is warped onto phase ``k`` of a reference
demonstration with multi-dimensional DTW and the K phase paths are stitched
into one path per demonstration (the end of phase k, ``(r_{k+1}-1,
d_{k+1}-1)``, is followed by the start of phase k+1 by a diagonal step, so
the stitched path is monotone with fixed endpoints). Phases of lengths
``n_k``, ``m_k`` cost ``sum_k n_k m_k`` DP cells instead of ``n m``: about
K times fewer for K phases of similar length.

The reference is the *medoid*: the demonstration with the smallest sum of
DTW distances to all others (distance-only DTW over all pairs), unless the
caller picks one. Pairs run in a thread pool; the numba kernel releases the
GIL. :func:`align` with ``bounds=None`` aligns whole sequences instead, for
comparison.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from learning.dtw import dtw_distance, dtw_path
from learning.errors import InvalidConfig

__all__ = ["Alignment", "align", "pair_distance", "pair_path", "warp_to_reference"]

FloatArray = NDArray[np.float64]
Bounds = NDArray[np.int64] | None


@dataclass(frozen=True, kw_only=True, eq=False)
class Alignment:
    """All demonstrations warped onto the reference's samples.

    Attributes:
        reference: index of the reference demonstration.
        paths: per demonstration, (L_d, 2) int64 pairs (reference sample,
            demonstration sample), monotone from (0, 0) to the last samples;
            the identity for the reference itself.
        distances: (D,) DTW distance of each demonstration to the reference,
            ``sqrt(sum_k D_k)`` over the phases (normalised channel units);
            0 for the reference.
        normalised: (D,) the same per sample, ``sqrt(sum_k D_k / (n + m))``:
            comparable across lengths and rates (used for outliers).
        pair_distances: (D, D) symmetric *normalised* distances of all pairs
            when the medoid was searched (the medoid minimises the row sums),
            else None.
        cells: DP cells filled by all DTW runs (medoid search included).
    """

    reference: int
    paths: list[NDArray[np.int64]]
    distances: FloatArray
    normalised: FloatArray
    pair_distances: FloatArray | None
    cells: int


def _phase_slices(n: int, bounds: Bounds) -> list[slice]:
    if bounds is None:
        return [slice(0, n)]
    return [slice(int(bounds[k]), int(bounds[k + 1])) for k in range(len(bounds) - 1)]


def _cells(na: int, nb: int, ba: Bounds, bb: Bounds) -> int:
    sa, sb = _phase_slices(na, ba), _phase_slices(nb, bb)
    return sum((x.stop - x.start) * (y.stop - y.start) for x, y in zip(sa, sb, strict=True))


def pair_distance(
    a: FloatArray, b: FloatArray, ba: Bounds = None, bb: Bounds = None, *, band: int | None = None
) -> float:
    """Phase-wise DTW distance ``sqrt(sum_k D_k)`` of (n, c) ``a`` and (m, c) ``b``.

    ``ba``/``bb`` are (K+1,) phase bounds (None: one phase, whole-sequence DTW);
    ``band`` is the Sakoe-Chiba half-width per phase [samples].
    """
    total = 0.0
    for x, y in zip(_phase_slices(len(a), ba), _phase_slices(len(b), bb), strict=True):
        total += dtw_distance(a[x], b[y], band=band) ** 2
    return float(np.sqrt(total))


def pair_path(
    a: FloatArray, b: FloatArray, ba: Bounds = None, bb: Bounds = None, *, band: int | None = None
) -> tuple[NDArray[np.int64], float]:
    """Stitched phase-wise warping path (L, 2) of ``a`` and ``b`` and its distance."""
    parts: list[NDArray[np.int64]] = []
    total = 0.0
    for x, y in zip(_phase_slices(len(a), ba), _phase_slices(len(b), bb), strict=True):
        res = dtw_path(a[x], b[y], band=band)
        parts.append(res.path + np.array([x.start, y.start]))
        total += res.distance**2
    return np.vstack(parts), float(np.sqrt(total))


class _Ticker:
    """Completed-fraction reports, from the calling thread only."""

    def __init__(self, total: int, progress: Callable[[float], None] | None) -> None:
        self.total = max(total, 1)
        self.done = 0
        self.progress = progress

    def tick(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done / self.total)


def _check_bounds(signals: Sequence[FloatArray], bl: list[Bounds]) -> None:
    if len(bl) != len(signals):
        raise InvalidConfig(f"got {len(bl)} phase bounds for {len(signals)} demonstrations")
    phases = {None if b is None else len(b) for b in bl}
    if len(phases) != 1:
        raise InvalidConfig("every demonstration needs the same number of phases")
    for d, (s, b) in enumerate(zip(signals, bl, strict=True)):
        if b is not None and (b[0] != 0 or b[-1] != len(s) or np.any(np.diff(b) < 1)):
            raise InvalidConfig(
                f"phase bounds of demonstration {d} must rise strictly from 0 to {len(s)}"
            )


def _medoid(
    signals: Sequence[FloatArray],
    bl: list[Bounds],
    band: int | None,
    pool: ThreadPoolExecutor,
    ticker: _Ticker,
) -> tuple[int, FloatArray, int]:
    """Reference minimising the summed per-sample distance; (D, D) distances; cells."""
    D = len(signals)
    pairs = list(combinations(range(D), 2))

    def job(p: tuple[int, int]) -> float:
        i, j = p
        d = pair_distance(signals[i], signals[j], bl[i], bl[j], band=band)
        return d / np.sqrt(len(signals[i]) + len(signals[j]))

    pair_d = np.zeros((D, D))
    cells = 0
    for (i, j), v in zip(pairs, pool.map(job, pairs), strict=True):
        pair_d[i, j] = pair_d[j, i] = v
        cells += _cells(len(signals[i]), len(signals[j]), bl[i], bl[j])
        ticker.tick()
    return int(np.argmin(pair_d.sum(axis=1))), pair_d, cells


def align(
    signals: Sequence[FloatArray],
    bounds: Sequence[NDArray[np.int64]] | None = None,
    *,
    reference: int | None = None,
    band: int | None = None,
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> Alignment:
    """Align every demonstration to a reference with (phase-wise) DTW.

    Args:
        signals: per demonstration, (n_d, c) normalised channels.
        bounds: per demonstration, (K+1,) phase bounds from
            :func:`learning.segment.segment_phases`; None for whole-sequence DTW.
        reference: reference index, or None for the medoid.
        band: Sakoe-Chiba half-width per phase [samples], None for none.
        workers: threads (None: CPU count).
        progress: called with the completed fraction 0..1 (from this thread).

    Raises:
        InvalidConfig: ``reference`` out of range, or bounds that do not
            describe the same number of non-empty phases for every demonstration.
    """
    D = len(signals)
    bl: list[Bounds] = [None] * D if bounds is None else list(bounds)
    _check_bounds(signals, bl)
    if reference is not None and not 0 <= reference < D:
        raise InvalidConfig(f"reference must be an index in 0..{D - 1} or None, got {reference}")
    ticker = _Ticker((D * (D - 1) // 2 if reference is None else 0) + D - 1, progress)
    cells = 0
    pair_d: FloatArray | None = None
    with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        if reference is None:
            reference, pair_d, cells = _medoid(signals, bl, band, pool, ticker)
        ref = reference
        others = [d for d in range(D) if d != ref]

        def job(d: int) -> tuple[NDArray[np.int64], float]:
            return pair_path(signals[ref], signals[d], bl[ref], bl[d], band=band)

        results: dict[int, tuple[NDArray[np.int64], float]] = {}
        for d, res in zip(others, pool.map(job, others), strict=True):
            results[d] = res
            ticker.tick()
    n_ref = len(signals[ref])
    identity = np.repeat(np.arange(n_ref, dtype=np.int64)[:, None], 2, axis=1)
    paths = [identity if d == ref else results[d][0] for d in range(D)]
    distances = np.array([0.0 if d == ref else results[d][1] for d in range(D)])
    lengths = np.array([n_ref + len(s) for s in signals], dtype=np.float64)
    cells += sum(_cells(n_ref, len(signals[d]), bl[ref], bl[d]) for d in others)
    return Alignment(
        reference=ref,
        paths=paths,
        distances=distances,
        normalised=distances / np.sqrt(lengths),
        pair_distances=pair_d,
        cells=cells,
    )


def warp_to_reference(path: NDArray[np.int64], values: FloatArray, n_ref: int) -> FloatArray:
    """Resample a demonstration onto the reference's samples along a path.

    Reference sample ``i`` gets the mean of the demonstration samples the
    path matches to it.

    Args:
        path: (L, 2) pairs (reference sample, demonstration sample).
        values: (n, c) or (n,) demonstration values (any units).
        n_ref: reference length.

    Returns:
        (n_ref, c) or (n_ref,) values, same units.
    """
    counts = np.bincount(path[:, 0], minlength=n_ref).astype(np.float64)
    v = values[path[:, 1]]
    if v.ndim == 1:
        return np.bincount(path[:, 0], weights=v, minlength=n_ref) / counts
    out = np.empty((n_ref, v.shape[1]))
    for c in range(v.shape[1]):
        out[:, c] = np.bincount(path[:, 0], weights=v[:, c], minlength=n_ref) / counts
    return out
