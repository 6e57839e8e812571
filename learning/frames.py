"""Task frames: rigid poses (rotation, origin) in the base frame.

A :class:`Frame` is a coordinate frame of the task, such as the start pose
of the TCP or the jack's pose, given by its rotation ``R`` (3, 3) and origin
``o`` (3,) in the base frame: a point ``p_local`` in the frame is
``R @ p_local + o`` in the base frame, a direction ``v_local`` (a force) is
``R @ v_local`` (directions rotate, they are not translated).

A demonstration's *situation* is a mapping ``name -> Frame``, for example
``{"start": Frame.planar(...), "jack": Frame.planar(...)}``.

Quaternions are ``wxyz`` throughout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from learning.errors import InvalidFrame

__all__ = ["Frame", "Situation", "checked_situation", "quat_from_matrix", "quat_mul"]

FloatArray = NDArray[np.float64]

#: Largest ``|R^T R - I|`` entry accepted for a rotation matrix.
ORTHONORMAL_TOL = 1e-6

#: A demonstration's (or a new situation's) frames by name.
Situation = Mapping[str, "Frame"]


def _array(name: str, value: Any, shape: tuple[int, ...]) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidFrame(f"frame {name} is not a numeric array: {exc}") from exc
    if arr.shape != shape:
        raise InvalidFrame(f"frame {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidFrame(f"frame {name} contains NaN or inf; only finite values allowed")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class Frame:
    """A rigid frame in the base frame.

    Attributes:
        rotation: (3, 3) proper rotation (orthonormal, det +1): columns are
            the frame's axes in the base frame.
        origin: (3,) the frame's origin in the base frame [m].

    Raises:
        InvalidFrame: wrong shapes, NaN/inf, or a rotation that is not
            orthonormal with determinant +1 (within 1e-6).
    """

    rotation: FloatArray
    origin: FloatArray

    def __post_init__(self) -> None:
        r = _array("rotation", self.rotation, (3, 3))
        o = _array("origin", self.origin, (3,))
        err = float(np.abs(r.T @ r - np.eye(3)).max())
        if err > ORTHONORMAL_TOL or np.linalg.det(r) <= 0:
            raise InvalidFrame(
                "frame rotation must be a proper rotation matrix (orthonormal within "
                f"{ORTHONORMAL_TOL:g}, determinant +1); got |R^T R - I| = {err:.3g}, "
                f"det = {np.linalg.det(r):.6g}"
            )
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "origin", o)

    @classmethod
    def identity(cls) -> Frame:
        """The base frame itself."""
        return cls(rotation=np.eye(3), origin=np.zeros(3))

    @classmethod
    def planar(cls, x: float, y: float, yaw: float, z: float = 0.0) -> Frame:
        """A frame at ``(x, y, z)`` [m] turned by ``yaw`` [rad] about the base z axis."""
        values: tuple[Any, ...] = (x, y, yaw, z)
        try:
            x, y, yaw, z = (float(v) for v in values)
        except (TypeError, ValueError) as exc:
            raise InvalidFrame(f"planar frame needs x, y, yaw, z numbers, got {values!r}") from exc
        if not all(math.isfinite(v) for v in (x, y, yaw, z)):
            raise InvalidFrame(f"planar frame needs finite x, y, yaw, z, got {values!r}")
        c, s = math.cos(yaw), math.sin(yaw)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return cls(rotation=rotation, origin=np.array([x, y, z], dtype=np.float64))

    @property
    def yaw(self) -> float:
        """Heading of the frame's x axis about the base z axis [rad], in (-pi, pi]."""
        return math.atan2(float(self.rotation[1, 0]), float(self.rotation[0, 0]))

    @property
    def quaternion(self) -> FloatArray:
        """(4,) the rotation as a unit quaternion (wxyz)."""
        return quat_from_matrix(self.rotation[None])[0]

    def compose(self, other: Frame) -> Frame:
        """``other`` (given relative to this frame) expressed in the base frame:
        rotation ``R @ R_other``, origin ``R @ o_other + o``. Applying a rigid
        motion ``M`` to a frame ``F`` is ``M.compose(F)``."""
        return Frame(
            rotation=self.rotation @ other.rotation,
            origin=self.rotation @ other.origin + self.origin,
        )

    def to_local(self, points: ArrayLike) -> FloatArray:
        """(n, 3) base-frame points [m] -> coordinates in this frame [m]."""
        return (np.asarray(points, dtype=np.float64) - self.origin) @ self.rotation

    def to_base(self, points: ArrayLike) -> FloatArray:
        """(n, 3) points in this frame [m] -> base-frame points [m]."""
        return np.asarray(points, dtype=np.float64) @ self.rotation.T + self.origin

    def rotate_to_local(self, vectors: ArrayLike) -> FloatArray:
        """(n, 3) base-frame directions (forces [N]) -> this frame's axes."""
        return np.asarray(vectors, dtype=np.float64) @ self.rotation

    def rotate_to_base(self, vectors: ArrayLike) -> FloatArray:
        """(n, 3) directions in this frame's axes -> base-frame directions."""
        return np.asarray(vectors, dtype=np.float64) @ self.rotation.T


def checked_situation(frames: Any, names: Sequence[str], *, what: str = "frames") -> list[Frame]:
    """The frames of ``frames`` (a mapping name -> Frame) in the order of ``names``.

    Raises:
        InvalidFrame: not a mapping, names that differ from ``names``, or a
            value that is not a :class:`Frame`.
    """
    if not isinstance(frames, Mapping):
        raise InvalidFrame(
            f"{what} must be a mapping of frame name to Frame with names {list(names)}, "
            f"got {type(frames).__name__}"
        )
    given: Mapping[Any, Any] = frames  # pyright: ignore[reportUnknownVariableType]
    keys: list[Any] = list(given)
    if not all(isinstance(k, str) for k in keys) or sorted(keys) != sorted(names):
        raise InvalidFrame(
            f"{what} has frames {[str(k) for k in keys]}; the model's frames are "
            f"{list(names)} (give exactly these names)"
        )
    out: list[Frame] = []
    for n in names:
        f = given[n]
        if not isinstance(f, Frame):
            raise InvalidFrame(f"{what}[{n!r}] must be a learning.Frame, got {type(f).__name__}")
        out.append(f)
    return out


def quat_from_matrix(r: FloatArray) -> FloatArray:
    """(n, 3, 3) rotations -> (n, 4) unit quaternions (wxyz, w >= 0 where possible).

    Picks, per matrix, the largest of 4w², 4x², 4y², 4z² as the pivot
    (Shepperd's method) so every branch divides by at least 1.
    """
    r = np.asarray(r, dtype=np.float64)
    tr = np.trace(r, axis1=1, axis2=2)
    d = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    piv = np.argmax(d, axis=1)
    q = np.empty((r.shape[0], 4))
    for k in range(4):
        sel = piv == k
        m = r[sel]
        if k == 0:
            s = 2.0 * np.sqrt(1.0 + tr[sel])
            q[sel] = np.column_stack(
                [0.25 * s, (m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s,
                 (m[:, 1, 0] - m[:, 0, 1]) / s]
            )  # fmt: skip
            continue
        i, j, h = k - 1, k % 3, (k + 1) % 3
        s = 2.0 * np.sqrt(np.maximum(1.0 + m[:, i, i] - m[:, j, j] - m[:, h, h], 1e-300))
        part = np.empty((m.shape[0], 4))
        part[:, 0] = (m[:, h, j] - m[:, j, h]) / s
        part[:, 1 + i] = 0.25 * s
        part[:, 1 + j] = (m[:, j, i] + m[:, i, j]) / s
        part[:, 1 + h] = (m[:, h, i] + m[:, i, h]) / s
        q[sel] = part
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quat_mul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a ⊗ b`` of (…, 4) quaternions (wxyz), broadcast."""
    p = np.asarray(a, dtype=np.float64)
    q = np.asarray(b, dtype=np.float64)
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )
