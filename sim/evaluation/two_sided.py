"""Two-sided motion: once it has reversed, a motion is a vibration, never a translation.

The invariant: a shifted fixture moves the part one way and it stays there; a motion
that came back by a swing of ``swing_min`` or more (or by regular swings of
``small_swing`` or more, :mod:`sim.evaluation.regular`) went both ways, which no shift
does. The evaluator keeps the flag for the rest of the run.
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.floor import last_swing
from sim.evaluation.regular import regular_swings
from sim.evaluation.swing import SwingTrack

__all__ = ["two_sided"]


@kernel
def two_sided(s: SwingTrack, ax: int, swing_min: float, small_swing: float, tol: float) -> bool:
    """Whether the motion of axis ``ax`` has reversed (see the module docstring)."""
    n = s.n_confirmed[ax]
    first = abs(s.confirmed[ax, 0] - s.baseline[ax]) if n < 2.0 else 0.0
    if max(last_swing(s, ax), first) >= swing_min:
        return True
    regular, s1, s2, _ = regular_swings(s, ax, tol)
    return regular and min(s1, s2) >= small_swing
