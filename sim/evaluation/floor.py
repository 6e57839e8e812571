"""The half-swing floor: a certain lower bound of the jack's amplitude.

The invariant: the part is inside the hole, so between two extremes of the vibration it
moves at least as far as the jack less the play, and a swing of the part spans at most
twice the jack's amplitude plus the play; half the largest swing the tracker has seen
since its last confirmed extreme (the running one included) never exceeds the jack's
amplitude by more than half the play, so the stop may act on it mid-swing, before a
whole swing is confirmed. (The play is the resolution band's, :mod:`sim.evaluation.stop`.)
A swing from wall to wall is the jack's less the play (:mod:`sim.evaluation.drag`): its
half plus half the play is the jack's amplitude, or, mid-swing, a bound of it.
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.drag import running_gaps, swing_gaps
from sim.evaluation.swing import SwingTrack

__all__ = ["half_swing_floor", "last_swing"]


@kernel
def last_swing(s: SwingTrack, ax: int) -> float:
    """The newest confirmed swing, extreme to extreme [m] (0 before two extremes)."""
    if s.n_confirmed[ax] < 2.0:
        return 0.0
    return abs(s.confirmed[ax, 0] - s.confirmed[ax, 1])


@kernel
def half_swing_floor(s: SwingTrack, ax: int, drag_force: float, play: float) -> float:
    """Half the larger of the newest swing and the motion in progress [m], each with the
    play it left out where it ran from wall to wall."""
    partial = abs(s.extreme[ax] - s.confirmed[ax, 0]) + running_gaps(s, ax, drag_force, play)
    swing = last_swing(s, ax) + swing_gaps(s, ax, 0, drag_force, play)
    return 0.5 * max(partial, swing)
