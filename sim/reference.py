"""The reference a run follows: positions, their covariance and the expected force.

Plain arrays (the learned model reaches ``sim`` this way); resampled to the
control period once, so that the executor reads one row per control step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.errors import InvalidParameter


@dataclass(frozen=True, kw_only=True)
class Reference:
    """A reference trajectory on a uniform time base.

    Attributes:
        t: (m,) times from 0 [s], uniform with period ``dt``.
        position: (m, 3) TCP reference, base frame [m].
        position_cov: (m, 3, 3) its covariance [m^2].
        force: (m, 3) expected force on the plug [N].
        force_cov: (m, 3, 3) its covariance [N^2].
    """

    t: np.ndarray
    position: np.ndarray
    position_cov: np.ndarray
    force: np.ndarray
    force_cov: np.ndarray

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

    @classmethod
    def from_model(cls, model: Any, dt: float = 0.001) -> Reference:
        """From any object with ``t``, ``position``, ``position_cov``, ``force`` (and
        optionally ``force_cov``) arrays, e.g. a learned model, resampled to ``dt``."""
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
        ref = cls(t=t - t[0], position=pos, position_cov=pcov, force=force, force_cov=fcov)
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

        return Reference(
            t=tq,
            position=interp(self.position),
            position_cov=interp(self.position_cov),
            force=interp(self.force),
            force_cov=interp(self.force_cov),
        )
