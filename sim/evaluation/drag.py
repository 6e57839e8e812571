"""Extremes at a wall: what the part's swing leaves out of the jack's.

The invariant: where the part touches a wall of its hole it sits at that wall's gap
from the jack's position, and the two walls' gaps add up to the play across the opening
(twice the clearance). At an extreme the part reached pushed by the wall behind it (the
force on it along the axis toward the extreme: it was dragged there), the jack's
position lies half the play beyond the part's; at one where it hit the wall ahead (a
push against its motion within ``impact_window``), half the play short of it, while
the jack's own extreme may lie further still. So a swing plus, at each of its two
ends, half the play (dragged) or minus half the play (hit) is the jack's swing, or,
with a hit, a lower bound of it, wherever the part sat in the hole before. An extreme
with neither adds nothing: the part floated within its play there.

A push counts only from ``drag_force`` up, and only its part beyond what friction on
the contact's other components could make (a floor drags the part at no gap, see
:func:`~sim.evaluation._step_kernel.fold_step`). A detent's ridge stands inward of its
wall and gives as the part passes: a push from behind through it places the part short
of the wall's gap, so while a spring touches the part only hits count (the evaluator
drops the tick's pushes from behind). A latch's spring tab pushes the part at no fixed
gap, and through it a wall holds the part at the tab's compression, so where there is a
latch the rule is off (:meth:`~sim.evaluation.config.EvaluationConfig.resolved`).
"""

from __future__ import annotations

from sim.evaluation._jit import kernel
from sim.evaluation.swing import KEPT, SwingTrack

__all__ = ["confirmed_gap", "running_gap", "running_gaps", "swing_gaps", "wall_gap"]


@kernel
def wall_gap(toward: float, against: float, drag_force: float, play: float) -> float:
    """What the jack's extreme lies beyond the part's [m], from the push toward the
    extreme at it (``toward``, [N], signed along the motion) and the largest push
    against the motion just after it (``against`` [N], >= 0): minus half the ``play``
    where the part hit the wall ahead, plus half where the wall behind dragged it, else 0."""
    if against >= drag_force and against > 0.0:
        return -0.5 * play
    if toward >= drag_force and toward > 0.0:
        return 0.5 * play
    return 0.0


@kernel
def confirmed_gap(s: SwingTrack, ax: int, j: int, drag_force: float, play: float) -> float:
    """:func:`wall_gap` of confirmed extreme ``j`` (0 newest)."""
    # the motion in progress runs from the newest confirmed extreme, so that one was
    # reached moving the other way, and the ones before alternate
    up = -s.direction[ax] if j % 2 == 0 else s.direction[ax]
    return wall_gap(up * s.f_confirmed[ax, j], s.lead_confirmed[ax, j], drag_force, play)


@kernel
def swing_gaps(s: SwingTrack, ax: int, j: int, drag_force: float, play: float) -> float:
    """What the jack's swing adds to the confirmed swing from extreme ``j + 1`` to ``j``
    (0 newest) at its two ends [m] (0 before there is that swing)."""
    if s.n_confirmed[ax] < j + 2.0 or j + 1 >= KEPT:
        return 0.0
    return confirmed_gap(s, ax, j, drag_force, play) + confirmed_gap(s, ax, j + 1, drag_force, play)


@kernel
def running_gap(s: SwingTrack, ax: int, drag_force: float, play: float) -> float:
    """:func:`wall_gap` of the running extreme (0 while the tracker is quiet)."""
    if s.direction[ax] == 0.0:
        return 0.0
    return wall_gap(s.direction[ax] * s.f_extreme[ax], s.lead[ax], drag_force, play)


@kernel
def running_gaps(s: SwingTrack, ax: int, drag_force: float, play: float) -> float:
    """The same for the motion in progress, from the newest confirmed extreme to the
    running one [m]."""
    if s.n_confirmed[ax] < 1.0 or s.direction[ax] == 0.0:
        return 0.0
    here = running_gap(s, ax, drag_force, play)
    return here + confirmed_gap(s, ax, 0, drag_force, play)
