"""Compiled per-step admittance law of :mod:`sim.control.admittance` (numba).

One call per 1 kHz control step replaces a dozen small numpy operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit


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
    """The discrete law of :mod:`sim.control.admittance` for one step (all arrays (3,))."""
    for i in range(3):
        # The expected force, capped at what the contact currently resists plus the
        # margin: neither the desired force nor the feedforward chase a contact
        # that has just given way.
        fe = f_exp[i]
        if fe > 0.0:
            fe = min(fe, max(force[i], 0.0) + ff_margin)
        elif fe < 0.0:
            fe = max(fe, min(force[i], 0.0) - ff_margin)
        f_des = fe + rc[i] * kadm[i] * (pos[i] - x_ref[i])
        e = force[i] - f_des
        off = (d_dt[i] * offset[i] + e) / den[i]
        off = min(max(off, -max_offset), max_offset)
        offset[i] = off
        out_cmd[i] = x_ref[i] + off
        out_ff[i] = -fe
