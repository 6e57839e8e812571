"""A half swing through the reference (trust 1): half a period and a bit.

The invariant: the reference is the jack's nominal centre, off it by at most the
clearance, so a swing from one side of the reference to the other spans the jack's
motion from one extreme to the next; half of it is the amplitude, and twice its duration
the period. It counts only from an extreme of the vibration: one at least
``extreme_ratio`` as far from the reference as the newest, or reached by a swing of
``swing_min`` or more (a small vibration about a reference off the jack's centre has
unequal sides); a wobble as the part touched the mouth, before the vibration reached it,
is neither (its half swing still bounds the amplitude through the floor,
:mod:`sim.evaluation.floor`).
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import SwingTrack

__all__ = ["through_reference"]


@kernel
def through_reference(s: SwingTrack, ax: int, swing_min: float, ratio: float) -> bool:
    """Whether the newest swing passes through the reference from an extreme of the
    vibration (two confirmed extremes on opposite sides)."""
    if s.n_confirmed[ax] < 2.0:
        return False
    c = s.confirmed[ax]
    if c[0] * c[1] >= 0.0:
        return False
    before = c[2] if s.n_confirmed[ax] >= 3.0 else s.baseline[ax]
    return abs(c[1]) >= ratio * abs(c[0]) or abs(c[1] - before) >= swing_min
