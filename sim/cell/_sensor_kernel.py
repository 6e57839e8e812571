"""Compiled reading of the wrist F/T sensor (numba): the force and torque the environment
exerts on the plug, base frame, with the plug's weight compensated (tare).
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
