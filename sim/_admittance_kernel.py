"""Compiled per-step work of admittance execution (numba): read the wrist force,
run the admittance law of :mod:`sim.admittance`, keep the evaluation window.

One call per 1 kHz control step replaces a dozen small numpy operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sim._swing_kernel import axis_component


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
def contact_wrench(
    ft: np.ndarray,
    xmat: np.ndarray,
    weight: np.ndarray,
    lever: np.ndarray,
    force: np.ndarray,
    torque: np.ndarray,
) -> None:
    """Force (3,) [N] and torque (3,) [N m] the environment exerts on the plug, base frame:
    :func:`contact_force`, and the sensor torque ``ft[3:6]`` rotated and negated less the
    weight's moment about the site (``lever``: site to the plug's centre of mass [m])."""
    contact_force(ft, xmat, weight, force)
    for i in range(3):
        torque[i] = -(xmat[3 * i] * ft[3] + xmat[3 * i + 1] * ft[4] + xmat[3 * i + 2] * ft[5])
    torque[0] -= lever[1] * weight[2] - lever[2] * weight[1]
    torque[1] -= lever[2] * weight[0] - lever[0] * weight[2]
    torque[2] -= lever[0] * weight[1] - lever[1] * weight[0]


@njit(cache=True, nogil=True)
def contact_wrenches(
    ft: np.ndarray,
    xmat: np.ndarray,
    weight: np.ndarray,
    lever: np.ndarray,
    force: np.ndarray,
    torque: np.ndarray,
) -> None:
    """:func:`contact_wrench` for each row: ``ft`` (n, 6), ``xmat`` (n, 9), ``lever``
    (n, 3) into ``force`` and ``torque`` (n, 3)."""
    for k in range(ft.shape[0]):
        contact_wrench(ft[k], xmat[k], weight, lever[k], force[k], torque[k])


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


@njit(cache=True, nogil=True)
def push_window(
    ring: np.ndarray, idx: np.ndarray, force: np.ndarray, peak: np.ndarray, rt: np.ndarray
) -> None:
    """Write ``rt @ force`` (3,) (the base-frame force along the evaluation's axes, the
    rows of ``rt`` (3, 3)) into the ring buffer ``ring`` (w, 3) at ``idx[0]``; advance
    ``idx[0]`` and count fills in ``idx[1]`` (saturating at w). ``peak`` (2,) keeps the
    largest |force| since the last evaluation tick and over the whole run."""
    i = idx[0]
    for j in range(3):
        ring[i, j] = axis_component(rt, force, j)
    w = ring.shape[0]
    idx[0] = (i + 1) % w
    if idx[1] < w:
        idx[1] += 1
    mag = np.sqrt(force[0] * force[0] + force[1] * force[1] + force[2] * force[2])
    peak[0] = max(peak[0], mag)
    peak[1] = max(peak[1], mag)


@njit(cache=True, nogil=True)
def assess_core(
    forces: np.ndarray,
    held: int,
    f_exp: np.ndarray,
    f_sigma: np.ndarray,
    band_min: np.ndarray,
    band_sigma: float,
    raw: np.ndarray,
    cand: np.ndarray,
    cand_time: np.ndarray,
    state: np.ndarray,
    min_ticks: int,
    hist: np.ndarray,
    ticks: int,
    hold: np.ndarray,
    period: float,
    translation_hold: float,
    vibration_changes: int,
    out_mean: np.ndarray,
    out_band: np.ndarray,
    out_prev: np.ndarray,
    out_changes: np.ndarray,
    out_class: np.ndarray,
) -> None:
    """One evaluation tick of :class:`sim.evaluation.ForceStateEvaluator` (see its module
    docstring): band, hysteresis and debounce of S, the history ring, H, and the class
    per axis (0 none, 1 translation, 2 vibration). ``ticks`` counts earlier ticks."""
    n_hist = hist.shape[0]
    k = ticks % n_hist
    n = min(ticks + 1, n_hist)
    for ax in range(3):
        m = 0.0
        for j in range(held):
            m += forces[j, ax]
        m = m / held if held > 0 else 0.0
        out_mean[ax] = m
        b = max(band_min[ax], band_sigma * f_sigma[ax])
        out_band[ax] = b
        err = m - f_exp[ax]
        r = raw[ax]
        if err > b:
            r = 1
        elif err < -b:
            r = -1
        elif not ((r == 1 and err > 0.5 * b) or (r == -1 and err < -0.5 * b)):
            r = 0
        raw[ax] = r
        cand_time[ax] = cand_time[ax] + 1 if r == cand[ax] else 1
        cand[ax] = r
        prev = state[ax]
        out_prev[ax] = prev
        if cand_time[ax] >= min_ticks:
            state[ax] = r
        s = state[ax]
        hist[k, ax] = s
        hold[ax] = hold[ax] + period if (s != 0 and s == prev) else 0.0
        changes = 0
        plus = False
        minus = False
        first = (ticks + 1 - n) % n_hist
        last_v = hist[first, ax]
        for j in range(n):
            v = hist[(first + j) % n_hist, ax]
            if j > 0 and v != last_v:
                changes += 1
            last_v = v
            plus = plus or v == 1
            minus = minus or v == -1
        out_changes[ax] = changes
        if plus and minus and changes >= vibration_changes:
            out_class[ax] = 2
        elif hold[ax] >= translation_hold and not (plus and minus):
            out_class[ax] = 1
        else:
            out_class[ax] = 0
