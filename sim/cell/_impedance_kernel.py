"""Compiled inner loop of the Cartesian impedance law (numba, no Python per step).

Kept apart from :mod:`sim.cell.impedance` so that the law reads in one place and
the compiled kernel is an implementation detail. ``cache=True`` keeps the
compiled code on disk between processes.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, fastmath=False)
def impedance_torque(
    jacp: np.ndarray,
    jacr: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    bias: np.ndarray,
    x: np.ndarray,
    xmat: np.ndarray,
    p_target: np.ndarray,
    r_target: np.ndarray,
    k: np.ndarray,
    d: np.ndarray,
    q0: np.ndarray,
    kn: float,
    dn: float,
    lim: np.ndarray,
    f_ff: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Write the 7 arm torques into ``tau``; see :class:`sim.cell.impedance.ImpedanceController`.

    Args:
        jacp, jacr: (3, nv) TCP Jacobians (the first 7 columns are the arm).
        q, qd, bias: (>=7,) joint positions [rad], velocities [rad/s], bias forces [N m].
        x: (3,) TCP position [m]; xmat: (9,) TCP rotation, row-major.
        p_target: (3,) [m]; r_target: (3, 3) target rotation.
        k, d: (6,) stiffness and damping; q0: (7,) posture; kn, dn: posture gains.
        lim: (7,) torque limits [N m]; f_ff: (3,) feedforward force [N].
    """
    jac = np.empty((6, 7))
    for i in range(3):
        for j in range(7):
            jac[i, j] = jacp[i, j]
            jac[3 + i, j] = jacr[i, j]
    e = np.empty(6)
    for i in range(3):
        e[i] = p_target[i] - x[i]
    # Orientation error: 0.5 * sum_c cross(R[:, c], Rt[:, c]).
    ex = 0.0
    ey = 0.0
    ez = 0.0
    for c in range(3):
        a0, a1, a2 = xmat[c], xmat[3 + c], xmat[6 + c]
        b0, b1, b2 = r_target[0, c], r_target[1, c], r_target[2, c]
        ex += a1 * b2 - a2 * b1
        ey += a2 * b0 - a0 * b2
        ez += a0 * b1 - a1 * b0
    e[3] = 0.5 * ex
    e[4] = 0.5 * ey
    e[5] = 0.5 * ez
    w = np.empty(6)
    for i in range(6):
        v = 0.0
        for j in range(7):
            v += jac[i, j] * qd[j]
        w[i] = k[i] * e[i] - d[i] * v
    for i in range(3):
        w[i] += f_ff[i]
    post = np.empty(7)
    for j in range(7):
        post[j] = kn * (q0[j] - q[j]) - dn * qd[j]
    jjt = jac @ jac.T
    jp = jac @ post
    y = np.linalg.solve(jjt, jp)
    for j in range(7):
        t = bias[j] + post[j]
        for i in range(6):
            t += jac[i, j] * (w[i] - y[i])
        tau[j] = min(max(t, -lim[j]), lim[j])
