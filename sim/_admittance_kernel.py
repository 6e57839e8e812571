"""Compiled per-step work of admittance execution (numba): read the wrist force,
run the admittance law of :mod:`sim.admittance`, keep the evaluation window.

One call per 1 kHz control step replaces a dozen small numpy operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def contact_force(ft: np.ndarray, xmat: np.ndarray, weight: np.ndarray, out: np.ndarray) -> None:
    """Force (3,) the environment exerts on the plug, base frame [N].

    Args:
        ft: (>=3,) filtered sensor force in the site frame (what the flange
            exerts on the plug subtree) [N].
        xmat: (9,) site rotation, row-major.
        weight: (3,) the plug subtree's weight m g [N].
    """
    for i in range(3):
        out[i] = (
            -(xmat[3 * i] * ft[0] + xmat[3 * i + 1] * ft[1] + xmat[3 * i + 2] * ft[2]) - weight[i]
        )


@njit(cache=True, nogil=True)
def admittance_step(
    force: np.ndarray,
    pos: np.ndarray,
    x_ref: np.ndarray,
    f_exp: np.ndarray,
    offset: np.ndarray,
    rc: np.ndarray,
    kadm: np.ndarray,
    d_dt: np.ndarray,
    den: np.ndarray,
    max_offset: float,
    ff_margin: float,
    out_cmd: np.ndarray,
    out_ff: np.ndarray,
) -> None:
    """The discrete law of :mod:`sim.admittance` for one step (all arrays (3,))."""
    for i in range(3):
        f_des = f_exp[i] + rc[i] * kadm[i] * (pos[i] - x_ref[i])
        e = force[i] - f_des
        off = (d_dt[i] * offset[i] + e) / den[i]
        off = min(max(off, -max_offset), max_offset)
        offset[i] = off
        out_cmd[i] = x_ref[i] + off
        fe = f_exp[i]
        if fe > 0.0:
            out_ff[i] = -min(fe, max(force[i], 0.0) + ff_margin)
        elif fe < 0.0:
            out_ff[i] = min(-fe, max(-force[i], 0.0) + ff_margin)
        else:
            out_ff[i] = 0.0


@njit(cache=True, nogil=True)
def push_window(ring: np.ndarray, idx: np.ndarray, force: np.ndarray) -> None:
    """Write ``force`` (3,) into the ring buffer ``ring`` (w, 3) at ``idx[0]``; advance
    ``idx[0]`` and count fills in ``idx[1]`` (saturating at w)."""
    i = idx[0]
    for j in range(3):
        ring[i, j] = force[j]
    w = ring.shape[0]
    idx[0] = (i + 1) % w
    if idx[1] < w:
        idx[1] += 1
