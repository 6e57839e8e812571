"""A run's orientation targets: the approach's turn and the rows that follow.

The approach turns the TCP from its orientation target at the start to the
reference's first one (smoothstep, with the position); then the reference's own
orientations, then the dwell holding its last.
"""

from __future__ import annotations

import math

import numpy as np

from sim.cell.kinematics import mat_to_quat
from sim.control.reference import quat_to_matrices

__all__ = ["plan_rotations", "turn_to"]


def turn_to(target_rotation: np.ndarray, q_ref: np.ndarray | None) -> float:
    """Angle [rad] between ``target_rotation`` (3, 3) and the reference's first
    orientation (``q_ref`` (N, 4) quaternions; 0 without one)."""
    if q_ref is None:
        return 0.0
    dot = abs(float(np.dot(mat_to_quat(target_rotation), q_ref[0])))
    return 2.0 * math.acos(min(1.0, dot))


def plan_rotations(
    target_rotation: np.ndarray, q_ref: np.ndarray | None, n_approach: int, n_dwell: int
) -> np.ndarray | None:
    """(N, 3, 3) rotation targets per row: the approach (``n_approach`` rows, turning from
    ``target_rotation``), the reference ``q_ref`` and the dwell (``n_dwell`` rows); None
    without a reference orientation."""
    if q_ref is None:
        return None
    q0 = mat_to_quat(target_rotation)
    if float(np.dot(q0, q_ref[0])) < 0.0:
        q0 = -q0
    a = np.arange(1, n_approach + 1) / max(n_approach, 1)
    s = (a * a * (3 - 2 * a))[:, None]
    q_app = (1.0 - s) * q0 + s * q_ref[0]
    q_app /= np.maximum(np.linalg.norm(q_app, axis=1, keepdims=True), 1e-12)
    return quat_to_matrices(np.concatenate([q_app, q_ref, np.repeat(q_ref[-1:], n_dwell, axis=0)]))
