"""Compiled kernels of :mod:`learning.dtw` (private).

The accumulated-cost matrix is filled in *strips* of ``_R = 4`` rows. Inside
a strip the four rows advance in a skewed wave: at step ``s`` row ``r``
computes column ``s - r``, so the four cells of one step are independent and
their min/add chains overlap in the CPU instead of waiting on each other
(a single row is one long serial chain, about 1.6x slower here).

Local cost ``||a_i - b_j||²`` of the four rows is computed one block of
``_BLK`` steps ahead (:func:`_cost4`): each value of ``b`` (transposed,
channel-major, contiguous slice views, so the loop compiles to SIMD) is
loaded once for the four rows and the block stays in L1 cache. Only one row
of accumulated cost is kept between strips (``prev``/``cur``, length m);
for the path each cell stores one ``uint8`` direction: 0 diagonal, 1 up
(``i-1``), 2 left (``j-1``); ties prefer diagonal, then up, as dtaidistance
does.

Cells outside the band get local cost ``+inf``; cells before column 0 or
after the strip's last column ("fake" cells of the skew) get ``+inf`` too
and write into padding, so the hot loop has no branches. Rows left over
after the last full strip are done one at a time with the same layout.

Direction layout: strip ``k`` (rows ``4k .. 4k+3``, union column range
``[col0, hi)``, ``sw = hi - col0 + 4``) starts at ``offs[k]``; row ``r`` of
it is ``dirs[offs[k] + r*sw : ...]`` and cell ``(i, j)`` sits at index
``j - col0 + r`` of that row.

Measured on a 2-core Xeon VM (AVX-512, numba 0.68): about 600 Mcell/s for an
8000 x 8000, 6-channel path (dtaidistance's C path: about 110).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from learning._jit import njit

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]

_R = 4  # rows per strip (number of interleaved dependency chains)
_BLK = 512  # steps per cost block: 4 rows x 512 float64 = 16 KiB, L1-resident
_INF = np.inf


@njit(nogil=True, cache=True, inline="always")
def _cell(dg: float, up: float, lf: float, c: float) -> tuple[float, np.uint8]:
    """One DP cell: ``c + min(dg, up, lf)`` and its direction (0 dg, 1 up, 2 left)."""
    b1 = up < dg
    mn = up if b1 else dg
    bl = lf < mn
    v = (lf if bl else mn) + c
    dr = np.uint8(2) if bl else np.uint8(b1)
    return v, dr


@njit(nogil=True, cache=True, fastmath={"contract"})
def _cost(  # noqa: PLR0917
    a: F64, i: int, bT: F64, c0: int, c1: int, lo_i: int, hi_i: int, out: F64
) -> None:
    """``out[t] = ||a[i] - b[c0 + t]||²`` for columns ``c0 <= c < c1``, ``+inf``
    where the column is outside the row's band ``[lo_i, hi_i)``.

    ``bT`` is (d, m) with d a multiple of 3 (zero-padded channels add 0).
    """
    v0 = max(c0, lo_i)
    v1 = min(c1, hi_i)
    if v1 <= v0:
        out[: c1 - c0] = _INF
        return
    out[: v0 - c0] = _INF
    out[v1 - c0 : c1 - c0] = _INF
    w = out[v0 - c0 : v1 - c0]
    n = v1 - v0
    d = bT.shape[0]
    for k in range(0, d, 3):
        x0 = a[i, k]
        x1 = a[i, k + 1]
        x2 = a[i, k + 2]
        b0 = bT[k, v0:v1]
        b1 = bT[k + 1, v0:v1]
        b2 = bT[k + 2, v0:v1]
        if k == 0:
            for t in range(n):
                u0 = x0 - b0[t]
                u1 = x1 - b1[t]
                u2 = x2 - b2[t]
                w[t] = u0 * u0 + u1 * u1 + u2 * u2
        else:
            for t in range(n):
                u0 = x0 - b0[t]
                u1 = x1 - b1[t]
                u2 = x2 - b2[t]
                w[t] = w[t] + (u0 * u0 + u1 * u1 + u2 * u2)


@njit(nogil=True, cache=True, fastmath={"contract"})
def _cost4(  # noqa: PLR0917
    a: F64, i0: int, bT: F64, c0: int, c1: int, lo: I64, hi: I64, C: F64
) -> None:
    """``C[r, t] = ||a[i0 + r] - b[c0 + t]||²`` for the 4 rows of a strip and
    columns ``c0 <= c < c1`` (each ``b`` value is loaded once for 4 rows);
    ``+inf`` outside ``[0, m)`` and outside row ``i0 + r``'s band.
    """
    m = bT.shape[1]
    v0 = max(c0, 0)
    v1 = min(c1, m)
    n = v1 - v0
    if n > 0:
        w0 = C[0, v0 - c0 : v1 - c0]
        w1 = C[1, v0 - c0 : v1 - c0]
        w2 = C[2, v0 - c0 : v1 - c0]
        w3 = C[3, v0 - c0 : v1 - c0]
        for k in range(0, bT.shape[0], 3):
            b0 = bT[k, v0:v1]
            b1 = bT[k + 1, v0:v1]
            b2 = bT[k + 2, v0:v1]
            x00 = a[i0, k]
            x01 = a[i0, k + 1]
            x02 = a[i0, k + 2]
            x10 = a[i0 + 1, k]
            x11 = a[i0 + 1, k + 1]
            x12 = a[i0 + 1, k + 2]
            x20 = a[i0 + 2, k]
            x21 = a[i0 + 2, k + 1]
            x22 = a[i0 + 2, k + 2]
            x30 = a[i0 + 3, k]
            x31 = a[i0 + 3, k + 1]
            x32 = a[i0 + 3, k + 2]
            first = k == 0
            for t in range(n):
                y0 = b0[t]
                y1 = b1[t]
                y2 = b2[t]
                u0 = x00 - y0
                u1 = x01 - y1
                u2 = x02 - y2
                e0 = u0 * u0 + u1 * u1 + u2 * u2
                u0 = x10 - y0
                u1 = x11 - y1
                u2 = x12 - y2
                e1 = u0 * u0 + u1 * u1 + u2 * u2
                u0 = x20 - y0
                u1 = x21 - y1
                u2 = x22 - y2
                e2 = u0 * u0 + u1 * u1 + u2 * u2
                u0 = x30 - y0
                u1 = x31 - y1
                u2 = x32 - y2
                e3 = u0 * u0 + u1 * u1 + u2 * u2
                if first:
                    w0[t] = e0
                    w1[t] = e1
                    w2[t] = e2
                    w3[t] = e3
                else:
                    w0[t] += e0
                    w1[t] += e1
                    w2[t] += e2
                    w3[t] += e3
    for r in range(_R):
        a0 = min(max(lo[i0 + r], c0), c1)
        a1 = min(max(hi[i0 + r], c0), c1)
        C[r, : a0 - c0] = _INF
        C[r, a1 - c0 : c1 - c0] = _INF


@njit(nogil=True, cache=True)
def strip_layout(lo: I64, hi: I64) -> I64:
    """Direction-store offsets: (n_strips + 1,) int64, last entry = total bytes."""
    n = lo.shape[0]
    ns = (n + _R - 1) // _R
    offs = np.zeros(ns + 1, np.int64)
    for k in range(ns):
        i0 = k * _R
        sw = hi[min(n - 1, i0 + _R - 1)] - lo[i0] + _R
        offs[k + 1] = offs[k] + sw * _R
    return offs


@njit(nogil=True, cache=True, fastmath={"contract"})
def _strip(  # noqa: PLR0917
    a: F64, bT: F64, lo: I64, hi: I64, i0: int, D: U8, prev: F64, cur: F64, C: F64
) -> None:
    """Rows ``i0 .. i0+3``: read ``D(i0-1, .)`` from ``prev``, write ``D(i0+3, .)``
    into ``cur`` and the directions into ``D`` (4 rows of ``sw`` bytes)."""
    pad = _R
    col0 = lo[i0]
    sw = hi[i0 + _R - 1] - col0 + _R
    D0 = D[0:sw]
    D1 = D[sw : 2 * sw]
    D2 = D[2 * sw : 3 * sw]
    D3 = D[3 * sw : 4 * sw]
    l0 = _INF  # l_r: the last value of row r (its left neighbour)
    l1 = _INF
    l2 = _INF
    l3 = _INF
    q0 = _INF  # q_r: the value before l_r (the next row's diagonal)
    q1 = _INF
    q2 = _INF
    nsteps = sw - 1
    for s0 in range(0, nsteps, _BLK):
        s1 = min(nsteps, s0 + _BLK)
        L = s1 - s0
        _cost4(a, i0, bT, col0 + s0 - _R + 1, col0 + s1, lo, hi, C)
        C0 = C[0, 3 : 3 + L]  # row r at step s reads column col0 + s - r
        C1 = C[1, 2 : 2 + L]
        C2 = C[2, 1 : 1 + L]
        C3 = C[3, 0:L]
        E0 = D0[s0:s1]
        E1 = D1[s0:s1]
        E2 = D2[s0:s1]
        E3 = D3[s0:s1]
        Pd = prev[pad + col0 + s0 : pad + col0 + s1]
        Pu = prev[pad + col0 + s0 + 1 : pad + col0 + s1 + 1]
        Qo = cur[pad + col0 + s0 - _R + 2 : pad + col0 + s1 - _R + 2]
        for t in range(L):  # 0-based loops on views: no index wraparound code
            v, dr = _cell(q2, l2, l3, C3[t])
            l3 = v
            E3[t] = dr
            Qo[t] = v
            v, dr = _cell(q1, l1, l2, C2[t])
            q2 = l2
            l2 = v
            E2[t] = dr
            v, dr = _cell(q0, l0, l1, C1[t])
            q1 = l1
            l1 = v
            E1[t] = dr
            v, dr = _cell(Pd[t], Pu[t], l0, C0[t])
            q0 = l0
            l0 = v
            E0[t] = dr


@njit(nogil=True, cache=True, fastmath={"contract"})
def _row(  # noqa: PLR0917
    a: F64, bT: F64, lo: I64, hi: I64, i: int, Dr: U8, shift: int, prev: F64, cur: F64
) -> None:
    """One row ``i`` (tail of the last strip): direction of column j at ``Dr[j - shift]``."""
    pad = _R
    c = np.empty(_BLK)
    cur[pad + lo[i]] = _INF  # D(i, lo[i] - 1): outside the band
    left = _INF
    for j0 in range(lo[i], hi[i], _BLK):
        j1 = min(hi[i], j0 + _BLK)
        _cost(a, i, bT, j0, j1, lo[i], hi[i], c)
        for j in range(j0, j1):
            v, dr = _cell(prev[pad + j], prev[pad + j + 1], left, c[j - j0])
            left = v
            cur[pad + j + 1] = v
            Dr[j - shift] = dr


@njit(nogil=True, cache=True)
def fill(  # noqa: PLR0917
    a: F64, bT: F64, lo: I64, hi: I64, offs: I64, dirs: U8, store: bool
) -> float:
    """Fill the DP; return the accumulated squared cost ``D(n-1, m-1)``.

    Args:
        a: (n, d) C-contiguous float64, d a multiple of 3.
        bT: (d, m) C-contiguous float64 (the second sequence, channel-major).
        lo, hi: (n,) int64 band: row i covers columns ``[lo[i], hi[i])``.
        offs: strip offsets from :func:`strip_layout` (used when ``store``).
        dirs: uint8 direction store, ``offs[-1]`` bytes when ``store``, else
            one strip's worth (reused: distance only).
        store: keep every strip's directions (for the path).
    """
    n = a.shape[0]
    m = bT.shape[1]
    pad = _R
    prev = np.full(m + 3 * pad + 2, _INF)  # prev[pad + j + 1] = D(i0 - 1, j)
    cur = np.full(m + 3 * pad + 2, _INF)
    prev[pad] = 0.0  # D(-1, -1)
    C = np.empty((_R, _BLK + _R))
    nfull = n // _R
    for k in range(nfull):
        base = offs[k] if store else 0
        _strip(a, bT, lo, hi, k * _R, dirs[base : base + offs[k + 1] - offs[k]], prev, cur, C)
        prev, cur = cur, prev
    if nfull * _R < n:  # tail rows, one at a time, same layout
        i0 = nfull * _R
        col0 = lo[i0]
        sw = hi[n - 1] - col0 + _R
        base = offs[nfull] if store else 0
        for i in range(i0, n):
            r = i - i0
            _row(a, bT, lo, hi, i, dirs[base + r * sw : base + (r + 1) * sw], col0 - r, prev, cur)
            prev, cur = cur, prev
    return float(prev[pad + m])


@njit(nogil=True, cache=True)
def backtrack(lo: I64, hi: I64, offs: I64, dirs: U8, n: int, m: int) -> I64:  # noqa: PLR0917
    """Optimal path from (n-1, m-1) back to (0, 0): (L, 2) int64, increasing."""
    path = np.empty((n + m - 1, 2), np.int64)
    i = n - 1
    j = m - 1
    k = 0
    while True:
        path[k, 0] = i
        path[k, 1] = j
        k += 1
        if i == 0 and j == 0:
            break
        s = i // _R
        r = i - s * _R
        i0 = s * _R
        col0 = lo[i0]
        sw = hi[min(n - 1, i0 + _R - 1)] - col0 + _R
        dr = dirs[offs[s] + r * sw + j - col0 + r]
        if dr == 0:
            i -= 1
            j -= 1
        elif dr == 1:
            i -= 1
        else:
            j -= 1
        if i < 0 or j < 0:  # cannot happen for a finite cost; never read out of bounds
            break
    return path[:k][::-1].copy()
