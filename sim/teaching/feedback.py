"""Force feedback signals for the teaching view: the wrist force and the haptic spring.

From one :class:`~sim.cell.core.CellState`: the compensated force the environment
exerts on the plug, its magnitude and a severity level for the colour code
and the warning, and the lag between the haptic target and the actual TCP
(the stretch of the impedance controller's virtual spring). All vectors are
(3,) in the base frame; forces in N, lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sim.cell.core import CellState
from sim.errors import InvalidParameter

ForceLevel = Literal["ok", "caution", "limit"]
#: Levels in increasing severity; ``LEVELS[i]`` is what :func:`force_levels` codes as ``i``.
LEVELS: tuple[ForceLevel, ...] = ("ok", "caution", "limit")


@dataclass(frozen=True, kw_only=True)
class FeedbackThresholds:
    """Force magnitudes that raise the severity level [N].

    Attributes:
        caution: from this magnitude on the level is "caution" (> 0).
        limit: from this magnitude on the level is "limit", the warning (> caution).
    """

    caution: float = 5.0
    limit: float = 15.0

    def __post_init__(self) -> None:
        c, lim = self.caution, self.limit
        if not (np.isfinite(c) and np.isfinite(lim) and 0.0 < c < lim <= 1000.0):
            raise InvalidParameter(
                f"force thresholds need 0 < caution < limit <= 1000 N, got caution={c}, limit={lim}"
            )


@dataclass(frozen=True, kw_only=True)
class ForceFeedback:
    """What the operator is shown at one instant.

    Attributes:
        time: simulation time [s].
        force: (3,) compensated force the environment exerts on the plug, base frame [N].
        magnitude: |force| [N].
        level: "ok", "caution" or "limit" by :class:`FeedbackThresholds`.
        fraction: magnitude / limit threshold (1.0 at the warning), for a gauge.
        stretch: (3,) haptic target minus actual TCP position, base frame [m]:
            the virtual spring's stretch (the robot lags or is blocked).
        stretch_length: |stretch| [m].
    """

    time: float
    force: np.ndarray
    magnitude: float
    level: ForceLevel
    fraction: float
    stretch: np.ndarray
    stretch_length: float

    @property
    def warning(self) -> bool:
        """The force is at or above the limit."""
        return self.level == "limit"

    def as_dict(self) -> dict[str, object]:
        """JSON-ready values (lists for vectors)."""
        return {
            "time": self.time,
            "force": self.force.tolist(),
            "magnitude": self.magnitude,
            "level": self.level,
            "fraction": self.fraction,
            "warning": self.warning,
            "stretch": self.stretch.tolist(),
            "stretch_length": self.stretch_length,
        }


def force_level(magnitude: float, thresholds: FeedbackThresholds | None = None) -> ForceLevel:
    """Severity of a force magnitude [N]."""
    th = thresholds or FeedbackThresholds()
    if magnitude >= th.limit:
        return "limit"
    if magnitude >= th.caution:
        return "caution"
    return "ok"


def force_levels(force: np.ndarray, thresholds: FeedbackThresholds | None = None) -> np.ndarray:
    """Severity codes (n,) int (indices into :data:`LEVELS`) of forces (n, 3) [N]."""
    th = thresholds or FeedbackThresholds()
    mag = np.linalg.norm(np.asarray(force, dtype=np.float64).reshape(-1, 3), axis=1)
    return (mag >= th.caution).astype(np.int64) + (mag >= th.limit)


def force_feedback(state: CellState, thresholds: FeedbackThresholds | None = None) -> ForceFeedback:
    """The feedback signals of one cell snapshot."""
    th = thresholds or FeedbackThresholds()
    force = np.array(state.force, dtype=np.float64)
    stretch = np.asarray(state.target, dtype=np.float64) - state.tcp_position
    mag = float(np.linalg.norm(force))
    force.setflags(write=False)
    stretch.setflags(write=False)
    return ForceFeedback(
        time=state.time,
        force=force,
        magnitude=mag,
        level=force_level(mag, th),
        fraction=mag / th.limit,
        stretch=stretch,
        stretch_length=float(np.linalg.norm(stretch)),
    )
