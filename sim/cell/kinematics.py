"""Small kinematic helpers on a MuJoCo model: orientation error and IK.

Rotation matrices are 3x3 with columns the child frame's axes expressed in
the base frame (``R_base_child``); quaternions are ``wxyz``.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: Orientation of the TCP for insertion: plug axis (+z) pointing down, the
#: latch side (+y) facing base +Y.
R_DOWN = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


def orientation_error(r_current: np.ndarray, r_target: np.ndarray) -> np.ndarray:
    """Rotation-vector-like error (3,) that rotates ``r_current`` towards ``r_target`` [rad].

    Uses ``0.5 * sum_i cross(c_i, t_i)`` over the columns, which equals
    ``sin(angle) * axis`` and is exact for small errors.
    """
    return 0.5 * np.cross(r_current.T, r_target.T).sum(axis=0)


def mat_to_quat(r: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r).reshape(9))
    return q


def solve_ik(
    model: mujoco.MjModel,
    site: str,
    position: np.ndarray,
    rotation: np.ndarray,
    q0: np.ndarray,
    *,
    iterations: int = 300,
    tol: float = 1e-7,
) -> np.ndarray:
    """Damped least-squares IK for the 7 arm joints; returns qpos (model.nq,).

    Raises:
        RuntimeError: the pose is not reached within ``tol`` (unreachable).
    """
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[:7] = q0
    sid = model.site(site).id
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    lo, hi = model.jnt_range[:7, 0], model.jnt_range[:7, 1]
    err = np.inf
    for _ in range(iterations):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        e = np.concatenate(
            [
                position - data.site_xpos[sid],
                orientation_error(data.site_xmat[sid].reshape(3, 3), rotation),
            ]
        )
        err = float(np.linalg.norm(e))
        if err < tol:
            break
        mujoco.mj_jacSite(model, data, jacp, jacr, sid)
        j = np.vstack([jacp[:, :7], jacr[:, :7]])
        dq = j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(6), e)
        # Secondary: stay near q0 (null space).
        n = np.eye(7) - np.linalg.pinv(j) @ j
        dq += n @ (0.1 * (q0 - data.qpos[:7]))
        data.qpos[:7] = np.clip(data.qpos[:7] + dq, lo, hi)
    if err > 1e-5:
        raise RuntimeError(f"IK did not converge for {site} at {position}: residual {err:.2e}")
    return data.qpos.copy()
