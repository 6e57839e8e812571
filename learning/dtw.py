r"""Multi-dimensional (dependent) dynamic time warping.

Both sequences are (n, d) and (m, d) arrays of the same d channels; the
local cost of matching sample ``i`` with sample ``j`` is the squared
Euclidean distance over all channels together (dependent DTW, ``DTW_D``):

.. math::

    c(i, j) = \lVert a_i - b_j \rVert_2^2, \qquad
    D(i, j) = c(i, j) + \min\{D(i-1, j-1),\ D(i-1, j),\ D(i, j-1)\},

with :math:`D(-1, -1) = 0` and every other border cell :math:`+\infty`.
The *distance* reported is :math:`\sqrt{D(n-1, m-1)}`, the same definition
as ``dtaidistance.dtw_ndim.distance`` (``inner_dist='squared euclidean'``).
The warping path starts at (0, 0), ends at (n-1, m-1) and each step moves
by (1, 1), (1, 0) or (0, 1).

Memory: one ``uint8`` direction per DP cell inside the band (about
``n * (band cells per row)`` bytes) plus O(m) floats; never an n x m float
matrix. The numba kernel releases the GIL, so pairs can run in threads.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from learning import _dtw_kernel as _k
from learning.errors import InvalidConfig, InvalidDemonstration

__all__ = ["DTWResult", "band_limits", "dtw_distance", "dtw_path"]


class DTWResult(NamedTuple):
    """Result of :func:`dtw_path`.

    Attributes:
        distance: :math:`\\sqrt{D(n-1, m-1)}` in the units of the inputs.
        path: (L, 2) int64 index pairs ``(i, j)``, monotone, from (0, 0) to
            (n-1, m-1), ``max(n, m) <= L <= n + m - 1``.
        cells: number of DP cells inside the band (the work done).
    """

    distance: float
    path: NDArray[np.int64]
    cells: int


def band_limits(n: int, m: int, band: int | None) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Column range ``[lo[i], hi[i])`` of each row for a Sakoe-Chiba band.

    Cell (i, j) is inside when
    ``-band - max(0, n-m) <= j - i <= band + max(0, m-n)``: the band is
    widened by the length difference so (n-1, m-1) is always reachable.
    These are exactly the cells of dtaidistance's ``window=band + 1``.

    Args:
        n, m: sequence lengths (>= 1).
        band: half-width in samples (>= 0), or None for the full matrix.

    Returns:
        lo, hi: (n,) int64 arrays.
    """
    i = np.arange(n, dtype=np.int64)
    if band is None:
        return np.zeros(n, np.int64), np.full(n, m, np.int64)
    if isinstance(band, bool) or int(band) != band or band < 0:
        raise InvalidConfig(f"band must be a whole number of samples >= 0 or None, got {band!r}")
    b = int(band)
    lo = np.clip(i - max(0, n - m) - b, 0, m)
    hi = np.clip(i + max(0, m - n) + b + 1, 0, m)
    return lo.astype(np.int64), hi.astype(np.int64)


def _prepare(x: ArrayLike, name: str) -> NDArray[np.float64]:
    """(n, d) float64 copy with d zero-padded to a multiple of 3 (adds 0 cost)."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InvalidDemonstration(
            f"{name} must be an (n, d) array with n, d >= 1, got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidDemonstration(f"{name} contains NaN or inf samples; DTW needs finite values")
    d = arr.shape[1]
    out = np.zeros((arr.shape[0], -(-d // 3) * 3))
    out[:, :d] = arr
    return out


def _setup(
    a: ArrayLike, b: ArrayLike, band: int | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    da = 1 if np.ndim(a) == 1 else np.shape(a)[-1]
    db = 1 if np.ndim(b) == 1 else np.shape(b)[-1]
    if da != db:
        raise InvalidDemonstration(f"a has {da} channels but b has {db}; both need the same")
    aa = _prepare(a, "a")
    bb = _prepare(b, "b")
    lo, hi = band_limits(aa.shape[0], bb.shape[0], band)
    return aa, np.ascontiguousarray(bb.T), lo, hi


def dtw_path(a: ArrayLike, b: ArrayLike, *, band: int | None = None) -> DTWResult:
    """Optimal warping path and distance between two multi-channel sequences.

    Args:
        a: (n, d) first sequence (a 1-D array is one channel).
        b: (m, d) second sequence, same channels and units as ``a``.
        band: Sakoe-Chiba half-width in samples (see :func:`band_limits`),
            None for no constraint.

    Returns:
        :class:`DTWResult` (distance, path, cells).
    """
    aa, bT, lo, hi = _setup(a, b, band)
    offs = _k.strip_layout(lo, hi)
    dirs = np.empty(int(offs[-1]), np.uint8)
    acc = _k.fill(aa, bT, lo, hi, offs, dirs, True)
    path = _k.backtrack(lo, hi, offs, dirs, aa.shape[0], bT.shape[1])
    return DTWResult(float(np.sqrt(acc)), path, int(np.sum(hi - lo)))


def dtw_distance(a: ArrayLike, b: ArrayLike, *, band: int | None = None) -> float:
    """:math:`\\sqrt{D(n-1, m-1)}` only (no path; O(m) memory).

    Args and units as :func:`dtw_path`.
    """
    aa, bT, lo, hi = _setup(a, b, band)
    offs = _k.strip_layout(lo, hi)
    dirs = np.empty(int(np.max(np.diff(offs))), np.uint8)
    return float(np.sqrt(_k.fill(aa, bT, lo, hi, offs, dirs, False)))
