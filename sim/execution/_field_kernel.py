"""Compiled signed distances for the force-field dry run (numba)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def box_union_sdf(
    points: np.ndarray,
    centres: np.ndarray,
    rots: np.ndarray,
    halves: np.ndarray,
    out_sd: np.ndarray,
    out_box: np.ndarray,
) -> None:
    """Signed distance of each point (n, 3) to the union of oriented boxes [m].

    Args:
        centres: (b, 3) box centres; rots: (b, 3, 3) R_base_box; halves: (b, 3) half sizes.
        out_sd: (n,) signed distance (negative inside); out_box: (n,) nearest box index.
    """
    n, b = points.shape[0], centres.shape[0]
    for i in range(n):
        best = np.inf
        arg = 0
        for k in range(b):
            d0 = points[i, 0] - centres[k, 0]
            d1 = points[i, 1] - centres[k, 1]
            d2 = points[i, 2] - centres[k, 2]
            out2 = 0.0
            qmax = -np.inf
            for a in range(3):
                loc = rots[k, 0, a] * d0 + rots[k, 1, a] * d1 + rots[k, 2, a] * d2
                q = abs(loc) - halves[k, a]
                if q > 0.0:
                    out2 += q * q
                qmax = max(qmax, q)
            sd = math.sqrt(out2) + min(qmax, 0.0)
            if sd < best:
                best = sd
                arg = k
        out_sd[i] = best
        out_box[i] = arg
