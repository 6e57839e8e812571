"""Demonstrations as validated arrays, and channel normalisation.

Any object with attributes ``t``, ``position`` and ``force`` (and optionally
``orientation`` and ``torque``) is accepted, for example
``sim.teaching.demonstration.Demonstration``; :func:`as_trajectories` turns each into
a frozen :class:`Trajectory` of float64 arrays and says precisely what is
wrong with a malformed one. Demonstrations may differ in length and rate.

Normalisation (:class:`ChannelScaler`): millimetres and newtons must weigh
comparably in DTW and K-means. Each channel is centred on its mean pooled
over all demonstrations; each *group* of channels (position, force) is then
divided by one scalar, the RMS over the group's channels of their pooled
standard deviations. One scalar per group keeps the geometry inside a group
(a 45° approach stays 45°) while position and force both end up with unit
RMS spread. A group that barely varies (spread below ``floor``: 1 mm, 0.1 N)
is divided by the floor instead, so its noise is not blown up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from learning.errors import InvalidDemonstration, NotEnoughDemonstrations

__all__ = ["ChannelScaler", "Trajectory", "as_trajectories", "assembly_task"]

FloatArray = NDArray[np.float64]

#: Smallest group spread used for scaling: position [m], force [N].
SCALE_FLOOR = (1e-3, 0.1)


@dataclass(frozen=True, kw_only=True, eq=False)
class Trajectory:
    """One demonstration as read-only float64 arrays.

    Attributes:
        t: (n,) sample times [s], strictly increasing.
        position: (n, 3) TCP position, base frame [m].
        force: (n, 3) contact force on the plug, base frame [N].
        orientation: (n, 4) TCP orientation quaternion (wxyz), or None.
        torque: (n, 3) contact torque, base frame [N m], or None.
    """

    t: FloatArray
    position: FloatArray
    force: FloatArray
    orientation: FloatArray | None = None
    torque: FloatArray | None = None

    def __post_init__(self) -> None:
        t = _checked("t", self.t, ())
        n = t.shape[0]
        if n < 2:
            raise InvalidDemonstration(f"a demonstration needs at least 2 samples, got {n}")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise InvalidDemonstration(
                f"t must be strictly increasing; t[{k + 1}] = {t[k + 1]:.6g} s "
                f"follows t[{k}] = {t[k]:.6g} s"
            )
        object.__setattr__(self, "t", t)
        for name, width in (("position", 3), ("force", 3), ("orientation", 4), ("torque", 3)):
            value = getattr(self, name)
            if value is None and name in ("orientation", "torque"):
                continue
            arr = _checked(name, value, (width,))
            if arr.shape[0] != n:
                raise InvalidDemonstration(
                    f"{name} has {arr.shape[0]} samples but t has {n}; they must match"
                )
            object.__setattr__(self, name, arr)

    @property
    def samples(self) -> int:
        """Number of samples n."""
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def signals(self) -> FloatArray:
        """(n, 6) ``[x, y, z, Fx, Fy, Fz]`` in SI units [m, N]."""
        return np.hstack([self.position, self.force])


def _checked(name: str, value: Any, tail: tuple[int, ...]) -> FloatArray:
    """Read-only float64 copy of ``value`` with shape (n, *tail), finite."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidDemonstration(f"{name} is not a numeric array: {exc}") from exc
    want = "(n" + "".join(f", {d}" for d in tail) + ")"
    if arr.ndim != 1 + len(tail):
        raise InvalidDemonstration(f"{name} must have shape {want}, got {arr.shape}")
    if arr.shape[1:] != tail:
        raise InvalidDemonstration(
            f"{name} must have shape {want}: {tail[0]} channels, got {arr.shape[1]}"
        )
    bad = ~np.isfinite(arr)
    if np.any(bad):
        k = int(np.argmax(bad.reshape(arr.shape[0], -1).any(axis=1)))
        raise InvalidDemonstration(
            f"{name} contains NaN or inf samples (first at sample {k}); only finite values allowed"
        )
    arr.setflags(write=False)
    return arr


def as_trajectories(demos: Sequence[Any], *, minimum: int = 2) -> list[Trajectory]:
    """Validate demonstrations and convert them to :class:`Trajectory`.

    Args:
        demos: objects with ``t`` (n,), ``position`` (n, 3) [m], ``force``
            (n, 3) [N] and optionally ``orientation`` (n, 4), ``torque`` (n, 3).
        minimum: fewest demonstrations accepted.

    Raises:
        NotEnoughDemonstrations: fewer than ``minimum``.
        InvalidDemonstration: a demonstration is malformed; the message
            gives its index and what is wrong.
    """
    demos = list(demos)
    if len(demos) < minimum:
        raise NotEnoughDemonstrations(
            f"learning needs at least {minimum} demonstrations, got {len(demos)}"
        )
    out: list[Trajectory] = []
    for k, demo in enumerate(demos):
        if isinstance(demo, Trajectory):
            out.append(demo)
            continue
        missing = [a for a in ("t", "position", "force") if not hasattr(demo, a)]
        if missing:
            raise InvalidDemonstration(
                f"demonstration {k} ({type(demo).__name__}) has no {', '.join(missing)}; "
                "each needs t, position and force arrays"
            )
        try:
            out.append(
                Trajectory(
                    t=demo.t,
                    position=demo.position,
                    force=demo.force,
                    orientation=getattr(demo, "orientation", None),
                    torque=getattr(demo, "torque", None),
                )
            )
        except InvalidDemonstration as exc:
            raise InvalidDemonstration(f"demonstration {k}: {exc}") from exc
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class ChannelScaler:
    """Affine per-channel normalisation ``z = (x - centre) / scale``.

    Attributes:
        centre: (6,) pooled channel means [m, m, m, N, N, N].
        scale: (6,) group scale, the same value for the 3 position channels
            [m] and for the 3 force channels [N].
    """

    centre: FloatArray
    scale: FloatArray

    @classmethod
    def fit(cls, signals: Sequence[FloatArray]) -> ChannelScaler:
        """Pool (n_i, 6) ``[position, force]`` arrays of all demonstrations."""
        pooled = np.vstack(list(signals))
        centre = pooled.mean(axis=0)
        std = pooled.std(axis=0)
        scale = np.empty(6)
        for g, floor in enumerate(SCALE_FLOOR):
            spread = math.sqrt(float(np.square(std[3 * g : 3 * g + 3]).mean()))
            scale[3 * g : 3 * g + 3] = max(spread, floor)
        return cls(centre=centre, scale=scale)

    def transform(self, x: FloatArray) -> FloatArray:
        """(n, 6) SI -> (n, 6) dimensionless."""
        return (x - self.centre) / self.scale


def assembly_task(demos: Sequence[Any]) -> str | None:
    """The assembly task the demonstrations name (``meta["task"]``), None where none
    does; demonstrations of different tasks are refused."""
    names: set[str | None] = set()
    for d in demos:
        meta: object = getattr(d, "meta", None)
        name: object = meta.get("task") if isinstance(meta, dict) else None  # type: ignore[union-attr]
        names.add(name if isinstance(name, str) else None)
    named = {n for n in names if n is not None}
    if len(named) > 1 or (named and None in names):
        shown = sorted(n if n is not None else "(none)" for n in names)
        raise InvalidDemonstration(
            f"the demonstrations are of different assembly tasks ({', '.join(shown)}); "
            "learn from demonstrations of one task"
        )
    return next(iter(named), None)
