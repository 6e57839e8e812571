"""A slow motion, measured from the reference: the part follows a slow jack.

The invariant: below about 2 Hz the expected force holds the part against one wall and
it moves with the fixture to within about a tenth of a millimetre, so an extreme of a
motion slow enough is the jack's extreme, and its distance from the reference (the
jack's nominal centre) is the amplitude, within the play. An extreme is slow enough when
it rose ``slow_rise`` s or longer from the crossing of the reference before it (a
quarter period), or ``follow_rise`` s or longer and came at least a half period after
the extreme before (``2 * follow_rise``: the half period of a sinusoid whose quarter
period is ``follow_rise``). So:

- the newest confirmed extreme, slow enough, is judged at its distance from the
  reference (alone, it is the first excursion of a slow vibration: trust 1, frequency
  from its rise);
- a slow motion that reversed on the far side of the reference (the extreme before was
  at least half ``swing_min`` from it, the extreme of a swing of ``swing_min``) is
  judged mid-swing at its running extreme's distance, a bound the stop may act on.

After the latch's click the part sits in a new seat, off the old one, and the reference
is no longer the jack's centre: the evaluator turns these rules off (infinite rises).
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import SwingTrack

__all__ = ["follows", "mid_swing_distance", "reference_distance"]


@kernel
def follows(rise: float, half: float, slow_rise: float, follow_rise: float) -> bool:
    """Whether a motion that rose ``rise`` s from the reference, ``half`` s after the
    extreme before, is slow enough to be measured from the reference."""
    return rise >= slow_rise or (rise >= follow_rise and half >= 2.0 * follow_rise)


@kernel
def reference_distance(s: SwingTrack, ax: int, slow_rise: float, follow_rise: float) -> float:
    """The newest confirmed extreme's distance from the reference [m] where its motion was
    slow enough, else 0."""
    c, tc = s.confirmed[ax], s.t_confirmed[ax]
    half = tc[0] - tc[1] if s.n_confirmed[ax] >= 2.0 else 0.0
    return abs(c[0]) if follows(s.rise[ax, 0], half, slow_rise, follow_rise) else 0.0


@kernel
def mid_swing_distance(
    s: SwingTrack, ax: int, swing_min: float, slow_rise: float, follow_rise: float
) -> float:
    """The running extreme's distance from the reference [m] for a slow motion that
    reversed on the far side of it, else 0."""
    e0 = s.confirmed[ax, 0]
    if s.direction[ax] == 0.0 or s.extreme[ax] * e0 >= 0.0 or abs(e0) < 0.5 * swing_min:
        return 0.0
    rise = s.t_extreme[ax] - s.t_rise[ax]
    half = s.t_extreme[ax] - s.t_confirmed[ax, 0]
    return abs(s.extreme[ax]) if follows(rise, half, slow_rise, follow_rise) else 0.0
