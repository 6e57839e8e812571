"""Regular swings (trust 2): two swings and their half periods that agree.

The invariant: a sinusoidal fixture makes the part swing between extremes that repeat;
once two consecutive swings and their half periods agree within ``regular``, the motion
is periodic, its amplitude is the mean half swing and its frequency the inverse of the
two half periods (about one period and a bit after the vibration reached the part).
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import SwingTrack

__all__ = ["regular_swings", "similar"]


@kernel
def similar(a: float, b: float, tol: float) -> bool:
    """Both positive and within ``tol`` of the larger."""
    return a > 0.0 and b > 0.0 and abs(a - b) <= tol * max(a, b)


@kernel
def regular_swings(s: SwingTrack, ax: int, tol: float) -> tuple[bool, float, float, float]:
    """Whether the last two swings and half periods agree within ``tol``, with the
    swings [m] (newest first) and the two half periods' sum [s] (zeros before three
    confirmed extremes)."""
    if s.n_confirmed[ax] < 3.0:
        return False, 0.0, 0.0, 0.0
    c, tc = s.confirmed[ax], s.t_confirmed[ax]
    s1, s2 = abs(c[0] - c[1]), abs(c[1] - c[2])
    h1, h2 = tc[0] - tc[1], tc[1] - tc[2]
    return similar(s1, s2, tol) and similar(h1, h2, tol), s1, s2, h1 + h2
