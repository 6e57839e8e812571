"""Checks of TCP targets: positions (3,) [m] and orientations (quaternion wxyz or rotation)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.errors import InvalidParameter

#: Largest angle between the plug's axis (TCP +z) and straight down that a target may ask [deg].
MAX_TILT_DEG = 60.0
_UNIT_TOL = 1e-3  # quaternion norm tolerance (JSON rounding); the quaternion is normalised
_ORTHO_TOL = 1e-6  # rotation matrix orthonormality tolerance


def check_vec3(name: str, value: object) -> np.ndarray:
    """``value`` as a (3,) float array of finite numbers, else :class:`InvalidParameter`."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{name} must be 3 numbers (x, y, z) [m], got {value!r:.60}"
        ) from None
    if arr.shape != (3,):
        raise InvalidParameter(f"{name} must be 3 numbers (x, y, z) [m], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be finite, got {arr.tolist()}")
    return arr


def as_rotation(value: object, name: str = "orientation") -> np.ndarray:
    """A (3, 3) rotation from a unit quaternion (4,) wxyz (norm within 1e-3 of 1;
    normalised) or a rotation matrix (3, 3) (orthonormal within 1e-6, determinant +1).

    Raises:
        InvalidParameter: anything else, with what is allowed.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.empty(0)
    if not np.all(np.isfinite(arr)) or arr.shape not in ((4,), (3, 3)):
        raise InvalidParameter(
            f"{name} must be a unit quaternion (w, x, y, z) or a 3x3 rotation of finite "
            f"numbers, got {value!r:.80}"
        )
    if arr.shape == (4,):
        norm = float(np.linalg.norm(arr))
        if abs(norm - 1.0) > _UNIT_TOL:
            raise InvalidParameter(
                f"{name} quaternion must have norm 1 (within {_UNIT_TOL:g}), got {norm:.6g}"
            )
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, arr / norm)
        rot = rot.reshape(3, 3)
    else:
        rot = arr.copy()
        if np.abs(rot.T @ rot - np.eye(3)).max() > _ORTHO_TOL or np.linalg.det(rot) < 0.0:
            raise InvalidParameter(
                f"{name} matrix must be a rotation (orthonormal within {_ORTHO_TOL:g}, det +1)"
            )
    return rot


def check_orientation(value: object, name: str = "target orientation") -> np.ndarray:
    """A TCP orientation as a (3, 3) rotation ``R_base_tcp`` (see :func:`as_rotation`)
    whose plug axis (the third column) is within :data:`MAX_TILT_DEG` of pointing
    down (base -z).

    Raises:
        InvalidParameter: anything else, with what is allowed.
    """
    rot = as_rotation(value, name)
    down = -float(rot[2, 2])
    if down < math.cos(math.radians(MAX_TILT_DEG)):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, down))))
        raise InvalidParameter(
            f"{name} tilts the plug {tilt:.1f} deg from pointing down; allowed at most "
            f"{MAX_TILT_DEG:g} deg"
        )
    return rot
