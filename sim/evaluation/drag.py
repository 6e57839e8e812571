"""Swings from wall to wall: the play that a dragged part's swing leaves out.

The invariant: a part dragged by a wall of its hole touches that wall. Moving in +, it
is pushed by the wall behind it (the contact force on it along the axis is positive)
and sits at the jack's position less that wall's gap; moving in -, at the jack's plus
the other wall's gap. The two gaps add up to the play across the opening (twice the
clearance), so a swing between two extremes that the part reached each pushed by the
wall behind it is the jack's swing less the play, exactly, wherever the part sat in the
hole before: the jack's swing is the part's plus the play. An extreme that the part
reached with no force toward it may have overshot toward the other wall, so it adds
nothing.

A force counts only from ``drag_force`` up: a latch's spring tab pushes the part with
under a newton at no fixed gap, so in a hole with a latch only a larger force is a
wall's (:meth:`~sim.evaluation.config.EvaluationConfig.resolved`).
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import KEPT, SwingTrack

__all__ = ["dragged", "running_play", "swing_play"]


@kernel
def dragged(value: float, neighbour: float, force: float, drag_force: float) -> bool:
    """Whether an extreme ``value`` [m] (a maximum where above its ``neighbour`` extreme,
    a minimum where below) was reached with the contact force ``force`` [N] toward it,
    of at least ``drag_force``."""
    return (value - neighbour) * force > 0.0 and abs(force) >= drag_force


@kernel
def _confirmed_dragged(s: SwingTrack, ax: int, j: int, drag_force: float) -> bool:
    c = s.confirmed[ax]
    n = int(s.n_confirmed[ax])
    if j + 1 < min(n, KEPT):
        return dragged(c[j], c[j + 1], s.f_confirmed[ax, j], drag_force)
    if j >= 1:
        return dragged(c[j], c[j - 1], s.f_confirmed[ax, j], drag_force)
    return False


@kernel
def swing_play(s: SwingTrack, ax: int, j: int, drag_force: float, play: float) -> float:
    """What the jack's swing adds to the confirmed swing from extreme ``j + 1`` to ``j``
    (0 newest) [m]: ``play`` where both ends were reached dragged, else 0."""
    if s.n_confirmed[ax] < j + 2.0 or j + 1 >= KEPT:
        return 0.0
    both = _confirmed_dragged(s, ax, j, drag_force) and _confirmed_dragged(s, ax, j + 1, drag_force)
    return play if both else 0.0


@kernel
def running_play(s: SwingTrack, ax: int, drag_force: float, play: float) -> float:
    """The same for the motion in progress, from the newest confirmed extreme to the
    running one [m]."""
    if s.n_confirmed[ax] < 1.0 or s.direction[ax] == 0.0:
        return 0.0
    c0, e = s.confirmed[ax, 0], s.extreme[ax]
    here = dragged(e, c0, s.f_extreme[ax], drag_force)
    there = dragged(c0, e, s.f_confirmed[ax, 0], drag_force)
    return play if here and there else 0.0
