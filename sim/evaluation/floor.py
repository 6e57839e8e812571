"""The half-swing floor: a certain lower bound of the jack's amplitude.

The invariant: the part is inside the hole, so between two extremes of the vibration it
moves at least as far as the jack less the play, and a swing of the part spans at most
twice the jack's amplitude plus the play; half the largest swing the tracker has seen
since its last confirmed extreme (the running one included) never exceeds the jack's
amplitude by more than half the play, so the stop may act on it mid-swing, before a
whole swing is confirmed. (The play is the resolution band's, :mod:`sim.evaluation.stop`.)
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import SwingTrack

__all__ = ["half_swing_floor", "last_swing"]


@kernel
def last_swing(s: SwingTrack, ax: int) -> float:
    """The newest confirmed swing, extreme to extreme [m] (0 before two extremes)."""
    if s.n_confirmed[ax] < 2.0:
        return 0.0
    return abs(s.confirmed[ax, 0] - s.confirmed[ax, 1])


@kernel
def half_swing_floor(s: SwingTrack, ax: int) -> float:
    """Half the larger of the newest swing and the motion in progress [m]."""
    partial = abs(s.extreme[ax] - s.confirmed[ax, 0])
    return 0.5 * max(partial, last_swing(s, ax))
