"""The reference a run follows: positions, their covariance, the expected force and,
when the model has one, the TCP orientation.

Plain arrays (the learned model reaches ``sim`` this way); resampled to the
control period once, so that the executor reads one row per control step.
A model taught at several jack poses is moved to a cell's jack first
(:func:`sim.experiments.generalise.reference_for_cell`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from sim.errors import InvalidParameter

_UNIT_TOL = 1e-3  # quaternion norm tolerance (stored models are normalised; files round)
#: How :meth:`Reference.from_model` uses a model's orientation.
OrientationUse = Literal["heading", "full", "none"]


@dataclass(frozen=True, kw_only=True)
class Reference:
    """A reference trajectory on a uniform time base.

    Attributes:
        t: (m,) times from 0 [s], uniform with period ``dt``.
        position: (m, 3) TCP reference, base frame [m].
        position_cov: (m, 3, 3) its covariance [m^2].
        force: (m, 3) expected force on the plug [N].
        force_cov: (m, 3, 3) its covariance [N^2].
        orientation: (m, 4) TCP orientation, unit quaternions wxyz, base frame, or
            None: the run leaves the orientation target as it is (``R_DOWN``).
    """

    t: np.ndarray
    position: np.ndarray
    position_cov: np.ndarray
    force: np.ndarray
    force_cov: np.ndarray
    orientation: np.ndarray | None = None
    #: the assembly task it was taught on (None: taught before tasks, RJ45's)
    task: str | None = None

    def __post_init__(self) -> None:
        m = self.t.shape[0] if self.t.ndim == 1 else -1
        shapes = {
            "position": (m, 3),
            "position_cov": (m, 3, 3),
            "force": (m, 3),
            "force_cov": (m, 3, 3),
        }
        if m < 2:
            raise InvalidParameter("a reference needs a 1-D time array with at least 2 samples")
        for name, shape in shapes.items():
            arr = getattr(self, name)
            if arr.shape != shape:
                raise InvalidParameter(f"reference {name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise InvalidParameter(f"reference {name} contains NaN or inf")
        if not np.all(np.isfinite(self.t)) or np.any(np.diff(self.t) <= 0):
            raise InvalidParameter("reference times must be finite and strictly increasing")
        if self.orientation is not None:
            q = np.asarray(self.orientation, dtype=np.float64)
            if q.shape != (m, 4) or not np.all(np.isfinite(q)):
                raise InvalidParameter(
                    f"reference orientation must be finite numbers of shape {(m, 4)} (wxyz), "
                    f"got {q.shape}"
                )
            norm = np.linalg.norm(q, axis=1)
            if np.any(np.abs(norm - 1.0) > _UNIT_TOL):
                raise InvalidParameter(
                    f"reference orientation must be unit quaternions (norm within {_UNIT_TOL:g} "
                    f"of 1), got norms {norm.min():.4g}..{norm.max():.4g}"
                )
            object.__setattr__(self, "orientation", q / norm[:, None])

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def force_sigma(self) -> np.ndarray:
        """(m, 3) standard deviation of the expected force per axis [N]."""
        return np.sqrt(np.maximum(np.diagonal(self.force_cov, axis1=1, axis2=2), 0.0))

    def rotations(self) -> np.ndarray | None:
        """(m, 3, 3) the orientation as rotations ``R_base_tcp``, or None without one."""
        return None if self.orientation is None else quat_to_matrices(self.orientation)

    @classmethod
    def from_model(
        cls, model: Any, dt: float = 0.001, *, orientation: OrientationUse = "heading"
    ) -> Reference:
        """From any object with ``t``, ``position``, ``position_cov``, ``force`` (and
        optionally ``force_cov`` and ``orientation`` (m, 4) wxyz) arrays, e.g. a learned
        model, resampled to ``dt``. A model taught with frames is taken at the situation
        its arrays are at (``model.at(...)`` moves it; see
        :func:`sim.experiments.generalise.reference_for_cell`).

        ``orientation``: "heading" (default) keeps the model's heading only, the plug
        pointing straight down turned about base z by the taught yaw
        (:func:`heading_only`); "full" keeps the model's orientation as it is; "none"
        drops it (the run holds its orientation target). The recorded orientation is
        measured: under contact the compliant wrist tilts a little (about 0.1 deg in the
        scripted insertions), and commanding that tilt again, with no torque to match
        it, presses the plug into the jack's wall (p95 |FY| up 10 % at 0.5 Hz).
        """
        if orientation not in ("heading", "full", "none"):
            raise InvalidParameter(
                f"orientation must be 'heading', 'full' or 'none', got {orientation!r}"
            )
        try:
            t = np.asarray(model.t, dtype=np.float64)
            pos = np.asarray(model.position, dtype=np.float64)
            pcov = np.asarray(model.position_cov, dtype=np.float64)
            force = np.asarray(model.force, dtype=np.float64)
        except AttributeError as exc:
            raise InvalidParameter(
                f"a reference needs t, position, position_cov and force arrays: {exc}"
            ) from exc
        fcov = getattr(model, "force_cov", None)
        fcov = np.zeros((t.shape[0], 3, 3)) if fcov is None else np.asarray(fcov, np.float64)
        quat = None if orientation == "none" else getattr(model, "orientation", None)
        quat = None if quat is None else np.asarray(quat, dtype=np.float64)
        if quat is not None and orientation == "heading":
            quat = heading_only(quat)
        ref = cls(
            t=t - t[0],
            position=pos,
            position_cov=pcov,
            force=force,
            force_cov=fcov,
            orientation=quat,
            task=getattr(model, "assembly_task", None),
        )
        return ref.resampled(dt)

    def resampled(self, dt: float) -> Reference:
        """Linear interpolation onto a uniform grid of period ``dt`` [s]."""
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"dt must be positive, got {dt}")
        if np.allclose(np.diff(self.t), dt, rtol=1e-6, atol=1e-9):
            return self
        tq = np.arange(0.0, self.duration + 0.5 * dt, dt)

        def interp(a: np.ndarray) -> np.ndarray:
            flat = a.reshape(a.shape[0], -1)
            cols = [np.interp(tq, self.t, flat[:, j]) for j in range(flat.shape[1])]
            return np.stack(cols, axis=1).reshape((tq.shape[0], *a.shape[1:]))

        quat = None
        if self.orientation is not None:  # same hemisphere row to row, then renormalised
            q = self.orientation.copy()
            flip = np.cumprod(np.where(np.sum(q[1:] * q[:-1], axis=1) < 0.0, -1.0, 1.0))
            q[1:] *= flip[:, None]
            quat = interp(q)
            quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        return Reference(
            t=tq,
            position=interp(self.position),
            position_cov=interp(self.position_cov),
            force=interp(self.force),
            force_cov=interp(self.force_cov),
            orientation=quat,
            task=self.task,
        )


def heading_only(q: np.ndarray) -> np.ndarray:
    """(n, 4) orientations wxyz -> (n, 4) the same headings with the plug pointing
    straight down: ``Rz(yaw) @ R_DOWN``, yaw the heading of the TCP's y axis (the
    latch side) about base z."""
    r = quat_to_matrices(np.asarray(q, dtype=np.float64))
    half = 0.5 * np.arctan2(-r[:, 0, 1], r[:, 1, 1])
    zero = np.zeros_like(half)
    return np.stack([zero, -np.sin(half), np.cos(half), zero], axis=1)


def quat_to_matrices(q: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions wxyz -> (n, 3, 3) rotations (vectorised)."""
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.empty((q.shape[0], 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r
