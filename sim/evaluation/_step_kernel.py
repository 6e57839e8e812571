"""Compiled per-control-step work of the evaluation (numba): the force window, and the
tick's deviation extremes and wall-contact points.

The evaluation's axes are the jack's (the rows of ``rt``, base frame -> jack frame); its
first :data:`N_LATERAL` axes, x across the opening and y along the slide, are those
along which the fixture can move the jack: the insertion's own push makes the deviation
along z, the third.
"""

from __future__ import annotations

import numpy as np

from sim.evaluation._jit import kernel

#: The evaluation's lateral axes are its first two (x, y of the jack's frame).
N_LATERAL = 2


@kernel
def axis_component(rt: np.ndarray, v: np.ndarray, ax: int) -> float:
    """Component ``ax`` of the base-frame vector ``v`` (3,) along the evaluation's axes
    (the rows of ``rt`` (3, 3))."""
    return rt[ax, 0] * v[0] + rt[ax, 1] * v[1] + rt[ax, 2] * v[2]


@kernel
def push_window(
    ring: np.ndarray, idx: np.ndarray, force: np.ndarray, peak: np.ndarray, rt: np.ndarray
) -> None:
    """Write ``rt @ force`` (3,) (the base-frame force along the evaluation's axes) into
    the ring buffer ``ring`` (w, 3) at ``idx[0]``; advance ``idx[0]`` and count fills in
    ``idx[1]`` (saturating at w). ``peak`` (2,) keeps the largest |force| since the last
    evaluation tick and over the whole run."""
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


@kernel
def reset_extremes(ext: np.ndarray) -> None:
    """Empty the tick's extremes ``ext`` (8, 3) (max, its time, min, its time, and the
    walls' pushes, :func:`fold_step`)."""
    for ax in range(3):
        ext[0, ax] = -np.inf
        ext[2, ax] = np.inf
        for r in range(4, 8):
            ext[r, ax] = 0.0


@kernel
def _fold_axis(ext: np.ndarray, ax: int, d: float, t: float, up: float, down: float) -> None:
    """One sample of axis ``ax`` into ``ext`` (8, 3): the deviation ``d`` [m] at ``t``
    [s] and a wall's push on the part along +axis (``up`` >= 0) and -axis (``down``
    <= 0) [N] (:func:`fold_step`)."""
    ext[6, ax] = max(ext[6, ax], up)
    ext[7, ax] = min(ext[7, ax], down)
    if d > ext[0, ax]:
        ext[0, ax], ext[1, ax], ext[4, ax] = d, t, up
    if d < ext[2, ax]:
        ext[2, ax], ext[3, ax], ext[5, ax] = d, t, down


@kernel
def fold_deviation(
    tcp: np.ndarray, x_ref: np.ndarray, t: float, ext: np.ndarray, rt: np.ndarray
) -> None:
    """Fold one deviation sample ``rt @ (tcp - x_ref)`` (3,) [m] at time ``t`` [s] into
    the tick's extremes ``ext`` (8, 3): rows max, time of max, min, time of min, with no
    wall's push; lateral axes only."""
    for ax in range(N_LATERAL):
        d = axis_component(rt, tcp, ax) - axis_component(rt, x_ref, ax)
        _fold_axis(ext, ax, d, t, 0.0, 0.0)


@kernel
def fold_step(
    tcp: np.ndarray,
    x_ref: np.ndarray,
    force: np.ndarray,
    t: float,
    ext: np.ndarray,
    walls: np.ndarray,
    wall_force: np.ndarray,
    rt: np.ndarray,
    mu: float,
) -> None:
    """One control-rate sample: the deviation ``tcp - x_ref`` (3,) [m] into the tick's
    extremes ``ext`` (8, 3) (a wall's push on the part along the axis: its part beyond
    what friction ``mu`` on the force's other components could make [N], signed; rows 4
    and 5: the push along +axis at the sample of the maximum, along -axis (negative) at
    the minimum's, 0 where none; rows 6 and 7: the tick's largest push along +axis and
    along -axis, 0 where none), and, per band of the contact fit, where the contact force
    (3,) [N] along a lateral axis exceeds the band's ``wall_force`` (NBAND,), into that
    wall's points ``walls`` (NBAND, 3, 2, NB, 3) (per wall, 0: force < 0, 1: force > 0,
    its points' sample count, sum of times [s] and of deviations [m]; one point per
    sample, the last point of a tick taking the rest). Positions and force are in the
    base frame."""
    nb = walls.shape[3]
    for ax in range(N_LATERAL):
        d = axis_component(rt, tcp, ax) - axis_component(rt, x_ref, ax)
        f = axis_component(rt, force, ax)
        perp = np.sqrt(max(force[0] ** 2 + force[1] ** 2 + force[2] ** 2 - f * f, 0.0))
        wall = max(abs(f) - mu * perp, 0.0)
        _fold_axis(ext, ax, d, t, wall if f > 0.0 else 0.0, -wall if f < 0.0 else 0.0)
        if abs(f) <= np.min(wall_force):
            continue  # no band's contact
        w = 0 if f < 0.0 else 1
        for band in range(wall_force.shape[0]):
            if abs(f) <= wall_force[band]:
                continue
            b = 0
            while b < nb - 1 and walls[band, ax, w, b, 0] > 0.0:
                b += 1
            walls[band, ax, w, b, 0] += 1.0
            walls[band, ax, w, b, 1] += t
            walls[band, ax, w, b, 2] += d
