"""The swing tracker: confirmed extremes of the TCP's deviation from its reference.

Per lateral axis, a reversal detector fed once per tick with the tick's deviation
extremes. A motion starts when the deviation leaves its quiet baseline by ``reversal``;
its running extreme is confirmed once the deviation has come back from it by
``max(reversal, reversal_fraction * |extreme - anchor|)`` (anchor: the extreme before, or
the baseline). A motion that makes no new extreme for ``settle`` s without reversing has
settled (a shift): the tracker goes quiet there, its baseline then following the
deviation with the time constant ``baseline_time``.

The invariant: the fixture moves the part only through contact, so the tracker runs only
within ``contact_hold`` s of a contact force (in free motion the deviation is the arm's
own tracking error). The crossings of the reference are tracked all the same: each
extreme keeps its rise, the time from the crossing before it (a quarter period of a
sinusoid), which the estimate's slow-motion rules read (:mod:`sim.evaluation.follow`).
A motion the fixture started before the part's first contact rose from its crossing, if
the deviation rose at ``pre_contact_speed`` or faster meanwhile; a slower drift (a
reference a few hundredths of a millimetre off the jack's centre) is not the motion's
start, which is then the contact.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sim.evaluation._jit import kernel
from sim.evaluation._step_kernel import N_LATERAL
from sim.evaluation.config import EvaluationConfig, params_of

__all__ = ["SwingParams", "SwingTrack", "forget_swings", "track"]

#: Confirmed extremes kept per axis (newest first).
KEPT = 3


class SwingTrack(NamedTuple):
    """The tracker's state per axis (3,), and per axis the last :data:`KEPT` confirmed
    extremes (3, KEPT), newest first.

    Attributes:
        direction: of the motion in progress (+1 rising, -1 falling, 0 quiet).
        extreme, t_extreme, t_rise: its running extreme [m], the extreme's time [s] and
            the last crossing of the reference before it [s] (its rise starts there).
        baseline: the quiet level the first excursion is measured from [m].
        t_start: when the motion in progress left the extreme before or the baseline [s].
        n_confirmed: confirmed extremes since the tracker was last quiet.
        t_cross, side: the last crossing of the reference [s], and the side since (+-1).
        in_contact: 1 while the part was in contact at the last tick.
        confirmed, t_confirmed, rise: the confirmed extremes [m], their times [s] and
            rise times [s].
        f_extreme, f_confirmed: a wall's push on the part toward the running extreme at
            its sample [N] (positive at a maximum, negative at a minimum, 0 where none;
            :func:`~sim.evaluation._step_kernel.fold_step`), and the same for the
            confirmed extremes (:mod:`sim.evaluation.drag` reads them).
        lead, lead_confirmed: the largest push against the motion within
            ``impact_window`` s after the running extreme (a wall ahead that the part hit
            there) [N, >= 0], and the same for the confirmed extremes.
    """

    direction: np.ndarray
    extreme: np.ndarray
    t_extreme: np.ndarray
    t_rise: np.ndarray
    baseline: np.ndarray
    t_start: np.ndarray
    n_confirmed: np.ndarray
    t_cross: np.ndarray
    side: np.ndarray
    in_contact: np.ndarray
    confirmed: np.ndarray
    t_confirmed: np.ndarray
    rise: np.ndarray
    f_extreme: np.ndarray
    f_confirmed: np.ndarray
    lead: np.ndarray
    lead_confirmed: np.ndarray

    @classmethod
    def empty(cls) -> SwingTrack:
        kept = ("confirmed", "t_confirmed", "rise", "f_confirmed", "lead_confirmed")
        return cls(**{f: np.zeros((3, KEPT) if f in kept else 3) for f in cls._fields})


class SwingParams(NamedTuple):
    """The tracker's thresholds (:class:`EvaluationConfig` fields): ``reversal`` [m],
    ``reversal_fraction``, ``settle`` [s], ``base_alpha`` (the baseline's first-order
    gain per tick, from ``baseline_time``), ``pre_contact_speed`` [m/s],
    ``impact_window`` [s], ``drag_force`` [N] (:mod:`sim.evaluation.drag`)."""

    reversal: float
    fraction: float
    settle: float
    base_alpha: float
    pre_contact_speed: float
    impact_window: float
    drag_force: float

    @classmethod
    def of(cls, c: EvaluationConfig) -> SwingParams:
        alpha = 1.0 - math.exp(-c.period / c.baseline_time)
        return params_of(
            cls,
            c,
            fraction=float(c.reversal_fraction),
            base_alpha=alpha,
            drag_force=c.wall_drag_force,
        )


@kernel
def _confirm(s: SwingTrack, ax: int) -> None:
    for j in range(KEPT - 1, 0, -1):
        s.confirmed[ax, j] = s.confirmed[ax, j - 1]
        s.t_confirmed[ax, j] = s.t_confirmed[ax, j - 1]
        s.rise[ax, j] = s.rise[ax, j - 1]
        s.f_confirmed[ax, j] = s.f_confirmed[ax, j - 1]
        s.lead_confirmed[ax, j] = s.lead_confirmed[ax, j - 1]
    s.f_confirmed[ax, 0] = s.f_extreme[ax]
    s.lead_confirmed[ax, 0] = s.lead[ax]
    s.confirmed[ax, 0] = s.extreme[ax]
    s.t_confirmed[ax, 0] = s.t_extreme[ax]
    s.rise[ax, 0] = s.t_extreme[ax] - s.t_rise[ax]
    s.n_confirmed[ax] += 1.0
    s.t_start[ax] = s.t_extreme[ax]


@kernel
def _extreme(s: SwingTrack, ax: int, value: float, t: float, force: float) -> None:
    """A new running extreme ``value`` [m] at ``t`` [s], the contact force toward it
    ``force`` [N] in its tick; its rise starts at the last crossing of the reference."""
    s.extreme[ax], s.t_extreme[ax], s.t_rise[ax] = value, t, s.t_cross[ax]
    s.f_extreme[ax] = force
    s.lead[ax] = 0.0


@kernel
def _needed(s: SwingTrack, p: SwingParams, ax: int, anchor: float, behind: float) -> float:
    """How far the deviation must come back from the running extreme to confirm it [m]:
    ``reversal_fraction`` of the motion, or, where the wall behind dragged the part to
    the extreme and still pushes it (``behind`` [N], along the motion), twice
    ``reversal``: a part that comes back against the wall that dragged it is carried
    back by that wall, so the jack itself turned, which no shift does."""
    carried = s.f_extreme[ax] >= p.drag_force and behind >= p.drag_force
    if carried:
        return 2.0 * p.reversal
    return max(p.reversal, p.fraction * abs(s.extreme[ax] - anchor))


@kernel
def _impacts(s: SwingTrack, p: SwingParams, ext: np.ndarray, t: float, ax: int) -> None:
    """Keep the pushes against the motion within ``impact_window`` after the running
    extreme and after the newest confirmed one (walls ahead that the part hit there)."""
    d = s.direction[ax]
    if d == 0.0:
        return
    if t - s.t_extreme[ax] <= p.impact_window:
        s.lead[ax] = max(s.lead[ax], -ext[7, ax] if d > 0.0 else ext[6, ax])
    if s.n_confirmed[ax] >= 1.0 and t - s.t_confirmed[ax, 0] <= p.impact_window:
        back = ext[6, ax] if d > 0.0 else -ext[7, ax]  # the confirmed extreme's motion was -d
        s.lead_confirmed[ax, 0] = max(s.lead_confirmed[ax, 0], back)


@kernel
def track(s: SwingTrack, p: SwingParams, ext: np.ndarray, t: float, active: bool) -> None:
    """Advance every lateral axis by one tick at ``t`` [s] with the tick's deviation
    extremes ``ext`` (8, 3) (max, its time, min, its time, the walls' pushes:
    :func:`~sim.evaluation._step_kernel.fold_step`); ``active``: the part touched
    something within ``contact_hold`` s."""
    for ax in range(N_LATERAL):
        if ext[2, ax] > ext[0, ax]:
            continue
        hi, t_hi, lo, t_lo = ext[0, ax], ext[1, ax], ext[2, ax], ext[3, ax]
        sign = 1.0 if hi + lo > 0.0 else -1.0
        # out of contact the arm's tracking error may sit a few microns to one side:
        # there being within ``reversal`` of the reference counts as being at it
        at_ref = (hi > 0.0 and lo < 0.0) or (not active and max(hi, -lo) <= p.reversal)
        if sign != s.side[ax] or at_ref:
            s.side[ax], s.t_cross[ax] = sign, t
        was_active = s.in_contact[ax] > 0.0
        s.in_contact[ax] = 1.0 if active else 0.0
        if not active:
            s.direction[ax], s.n_confirmed[ax], s.t_start[ax] = 0.0, 0.0, t
            s.baseline[ax] = 0.5 * (hi + lo)
            continue
        drift = abs(0.5 * (hi + lo))
        if not was_active and drift < p.pre_contact_speed * (t - s.t_cross[ax]):
            s.t_cross[ax] = t
        d = s.direction[ax]
        if d == 0.0:
            if hi - s.baseline[ax] >= p.reversal:
                s.direction[ax] = 1.0
                _extreme(s, ax, hi, t_hi, ext[4, ax])
            elif s.baseline[ax] - lo >= p.reversal:
                s.direction[ax] = -1.0
                _extreme(s, ax, lo, t_lo, ext[5, ax])
            else:
                s.baseline[ax] += p.base_alpha * (0.5 * (hi + lo) - s.baseline[ax])
                s.t_start[ax] = t
            continue
        anchor = s.confirmed[ax, 0] if s.n_confirmed[ax] > 0 else s.baseline[ax]
        if d > 0.0:
            if hi > s.extreme[ax]:
                _extreme(s, ax, hi, t_hi, ext[4, ax])
            back = s.extreme[ax] - lo if t_lo >= s.t_extreme[ax] else 0.0  # a min after the max
            if back >= _needed(s, p, ax, anchor, ext[6, ax]):
                _confirm(s, ax)
                s.direction[ax] = -1.0
                _extreme(s, ax, lo, t_lo, ext[5, ax])
        else:
            if lo < s.extreme[ax]:
                _extreme(s, ax, lo, t_lo, ext[5, ax])
            back = hi - s.extreme[ax] if t_hi >= s.t_extreme[ax] else 0.0
            if back >= _needed(s, p, ax, anchor, -ext[7, ax]):
                _confirm(s, ax)
                s.direction[ax] = 1.0
                _extreme(s, ax, hi, t_hi, ext[4, ax])
        _impacts(s, p, ext, t, ax)
        if t - s.t_extreme[ax] > p.settle:
            s.direction[ax] = 0.0
            s.n_confirmed[ax] = 0.0
            s.baseline[ax] = 0.5 * (hi + lo)
            s.t_start[ax] = t


@kernel
def forget_swings(s: SwingTrack, deviation: np.ndarray) -> None:
    """Make every lateral tracker quiet at ``deviation`` (3,) [m] (the evaluation's axes),
    forgetting its confirmed extremes; the crossings of the reference are kept."""
    for ax in range(N_LATERAL):
        s.direction[ax], s.n_confirmed[ax], s.baseline[ax] = 0.0, 0.0, deviation[ax]
