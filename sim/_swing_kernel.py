"""Compiled swing tracking of the TCP's deviation from its reference (numba).

The control loop folds every 1 kHz deviation sample into per-tick extremes
(:func:`fold_deviation`); once per evaluation tick :func:`swing_tick` feeds
those extremes to a reversal detector per axis, which keeps the last few
confirmed extremes (value and time). :mod:`sim.evaluation` turns them into
amplitude, frequency and trust; its module docstring states the method.

State layout, one row per axis (``swing`` (3, N_STATE) float64):

- ``DIR``: direction of the motion in progress (+1 rising, -1 falling, 0 quiet);
- ``EXT``, ``T_EXT``: running extreme of the motion in progress [m], its time [s];
- ``BASE``: the quiet baseline the first excursion is measured from [m];
- ``T_START``: when the motion in progress left the previous extreme or the baseline [s];
- ``N``: confirmed extremes since the tracker was last quiet;
- ``E0..E2``, ``TE0..TE2``, ``R0..R2``: the last three confirmed extremes [m], their times
  [s] and rise times (from the last crossing of the reference before each) [s], newest
  first;
- ``T_ZERO``, ``SIGN``: when the deviation last crossed zero (the reference) [s], and
  its sign since;
- ``ACTIVE``: 1 while the plug was in contact at the last tick, else 0;
- ``T_RISE``: the last crossing before the running extreme [s] (its rise starts there:
  the deviation may cross the reference again, on its way back, before the extreme
  is confirmed).
"""

from __future__ import annotations

import numpy as np
from numba import njit

DIR, EXT, T_EXT, BASE, T_START, N = 0, 1, 2, 3, 4, 5
E0, TE0, R0 = 6, 9, 12
T_ZERO, SIGN, ACTIVE, T_RISE = 15, 16, 17, 18
N_STATE = 19
#: Slowest mean speed [m/s] from the reference (its last crossing, or out of contact the
#: last tick within ``reversal`` of it) to the plug's first contact for a slow first
#: excursion's rise to be timed from there (the plug can touch the wall 0.3 mm into a
#: slow rise, about 0.8 mm/s at 0.3 Hz and 1 mm); a slower drift is not the excursion's
#: start (a task-parameterised reference can sit 0.06 mm off the jack's centre for
#: seconds before the plug arrives): the rise is then timed from the contact.
PRE_CONTACT_SPEED = 0.25e-3


@njit(cache=True, nogil=True)
def fold_deviation(
    tcp: np.ndarray,
    x_ref: np.ndarray,
    t: float,
    ext: np.ndarray,
    lateral: np.ndarray,
    rt: np.ndarray,
) -> None:
    """Fold one deviation sample ``rt @ (tcp - x_ref)`` (3,) [m] at time ``t`` [s] into
    ``ext`` (4, 3): rows max, time of max, min, time of min (reset by
    :func:`reset_extremes`). ``rt`` (3, 3) turns base-frame vectors into the evaluation's
    axes. Only axes with ``lateral[ax]`` are tracked."""
    for ax in range(3):
        if not lateral[ax]:
            continue
        d = axis_component(rt, tcp, ax) - axis_component(rt, x_ref, ax)
        if d > ext[0, ax]:
            ext[0, ax] = d
            ext[1, ax] = t
        if d < ext[2, ax]:
            ext[2, ax] = d
            ext[3, ax] = t


@njit(cache=True, nogil=True)
def axis_component(rt: np.ndarray, v: np.ndarray, ax: int) -> float:
    """Component ``ax`` of the base-frame vector ``v`` (3,) along the evaluation's axes
    (the rows of ``rt`` (3, 3))."""
    return rt[ax, 0] * v[0] + rt[ax, 1] * v[1] + rt[ax, 2] * v[2]


@njit(cache=True, nogil=True)
def reset_extremes(ext: np.ndarray) -> None:
    for ax in range(3):
        ext[0, ax] = -np.inf
        ext[2, ax] = np.inf


@njit(cache=True, nogil=True)
def _confirm(s: np.ndarray, ax: int) -> None:
    for j in (2, 1):
        s[ax, E0 + j] = s[ax, E0 + j - 1]
        s[ax, TE0 + j] = s[ax, TE0 + j - 1]
        s[ax, R0 + j] = s[ax, R0 + j - 1]
    s[ax, E0] = s[ax, EXT]
    s[ax, TE0] = s[ax, T_EXT]
    s[ax, R0] = s[ax, T_EXT] - s[ax, T_RISE]
    s[ax, N] += 1.0
    s[ax, T_START] = s[ax, T_EXT]


@njit(cache=True, nogil=True)
def _extreme(s: np.ndarray, ax: int, value: float, t: float) -> None:
    """A new running extreme ``value`` [m] at ``t`` [s]; its rise starts at the last
    crossing of the reference, kept with it (``T_RISE``)."""
    s[ax, EXT], s[ax, T_EXT], s[ax, T_RISE] = value, t, s[ax, T_ZERO]


@njit(cache=True, nogil=True)
def swing_tick(
    s: np.ndarray,
    ext: np.ndarray,
    t: float,
    lateral: np.ndarray,
    reversal: float,
    fraction: float,
    settle: float,
    base_alpha: float,
    active: bool,
) -> None:
    """Advance the reversal detector of every lateral axis by one tick.

    A motion starts when the deviation leaves the baseline by ``reversal`` [m]; its
    extreme is confirmed once the deviation has come back from it by
    ``max(reversal, fraction * |extreme - anchor|)`` (anchor: the previous confirmed
    extreme, or the baseline). A motion that makes no new extreme for ``settle`` s
    without reversing has settled (a shift): the tracker goes quiet there. While quiet
    the baseline follows the deviation (first order, ``base_alpha`` per tick).
    ``active`` False (no contact: the fixture cannot move the plug) keeps it quiet; the
    crossings of the reference are tracked all the same (the rise of a slow first
    excursion is timed from its crossing, also when the plug's first contact came later,
    if the deviation rose at :data:`PRE_CONTACT_SPEED` or faster meanwhile).
    """
    for ax in range(3):
        if not lateral[ax] or ext[2, ax] > ext[0, ax]:
            continue
        hi, t_hi, lo, t_lo = ext[0, ax], ext[1, ax], ext[2, ax], ext[3, ax]
        # the last crossing of the reference, in contact or not: a motion the fixture
        # started before the plug's first contact rose from there
        sign = 1.0 if hi + lo > 0.0 else -1.0
        # out of contact the arm's tracking error may sit a few microns to one side: there
        # being within ``reversal`` of the reference counts as being at it
        at_ref = (hi > 0.0 and lo < 0.0) or (not active and max(hi, -lo) <= reversal)
        if sign != s[ax, SIGN] or at_ref:
            s[ax, SIGN], s[ax, T_ZERO] = sign, t
        was_active = s[ax, ACTIVE] > 0.0
        s[ax, ACTIVE] = 1.0 if active else 0.0
        if not active:
            s[ax, DIR], s[ax, N], s[ax, T_START] = 0.0, 0.0, t
            s[ax, BASE] = 0.5 * (hi + lo)
            continue
        if not was_active and abs(0.5 * (hi + lo)) < PRE_CONTACT_SPEED * (t - s[ax, T_ZERO]):
            s[ax, T_ZERO] = t
        d = s[ax, DIR]
        if d == 0.0:
            if hi - s[ax, BASE] >= reversal:
                s[ax, DIR] = 1.0
                _extreme(s, ax, hi, t_hi)
            elif s[ax, BASE] - lo >= reversal:
                s[ax, DIR] = -1.0
                _extreme(s, ax, lo, t_lo)
            else:
                s[ax, BASE] += base_alpha * (0.5 * (hi + lo) - s[ax, BASE])
                s[ax, T_START] = t
            continue
        anchor = s[ax, E0] if s[ax, N] > 0 else s[ax, BASE]
        if d > 0.0:
            if hi > s[ax, EXT]:
                _extreme(s, ax, hi, t_hi)
            back = s[ax, EXT] - lo if t_lo >= s[ax, T_EXT] else 0.0  # a min after the max
            if back >= max(reversal, fraction * abs(s[ax, EXT] - anchor)):
                _confirm(s, ax)
                s[ax, DIR] = -1.0
                _extreme(s, ax, lo, t_lo)
        else:
            if lo < s[ax, EXT]:
                _extreme(s, ax, lo, t_lo)
            back = hi - s[ax, EXT] if t_hi >= s[ax, T_EXT] else 0.0
            if back >= max(reversal, fraction * abs(s[ax, EXT] - anchor)):
                _confirm(s, ax)
                s[ax, DIR] = 1.0
                _extreme(s, ax, hi, t_hi)
        if t - s[ax, T_EXT] > settle:
            s[ax, DIR] = 0.0
            s[ax, N] = 0.0
            s[ax, BASE] = 0.5 * (hi + lo)
            s[ax, T_START] = t


@njit(cache=True, nogil=True)
def forget_swings(s: np.ndarray, deviation: np.ndarray, lateral: np.ndarray) -> None:
    """Make every lateral tracker quiet at ``deviation`` (3,) [m] (the evaluation's
    axes), forgetting its confirmed extremes; the crossings of the reference are kept."""
    for ax in range(3):
        if lateral[ax]:
            s[ax, DIR], s[ax, N], s[ax, BASE] = 0.0, 0.0, deviation[ax]


@njit(cache=True, nogil=True)
def _similar(a: float, b: float, tol: float) -> bool:
    return a > 0.0 and b > 0.0 and abs(a - b) <= tol * max(a, b)


@njit(cache=True, nogil=True)
def _follows(rise: float, half: float, slow_rise: float, follow_rise: float) -> bool:
    """Whether a motion that rose ``rise`` s from the reference, ``half`` s after the
    extreme before, is slow enough to be measured from the reference."""
    return rise >= slow_rise or (rise >= follow_rise and half >= 2.0 * follow_rise)


@njit(cache=True, nogil=True)
def swing_estimate(
    s: np.ndarray,
    lateral: np.ndarray,
    slow_rise: float,
    follow_rise: float,
    swing_min: float,
    small_swing: float,
    regular: float,
    out_amp: np.ndarray,
    out_freq: np.ndarray,
    out_trust: np.ndarray,
    out_lower: np.ndarray,
    out_reversed: np.ndarray,
) -> None:
    """Amplitude [m], frequency [Hz], trust (0, 1, 2), the amplitude's certain lower
    bound [m] and the two-sided flag per axis, from the tracker state ``s`` (see
    :mod:`sim.evaluation` for what each trust level has seen). An extreme is measured
    from the reference when the motion to it is slow enough for the plug to follow the
    jack: it rose ``slow_rise`` s or longer, or it rose ``follow_rise`` s or longer and
    came ``2 follow_rise`` s or longer after the extreme before (half a period)."""
    for ax in range(3):
        out_amp[ax] = 0.0
        out_freq[ax] = 0.0
        out_trust[ax] = 0
        out_lower[ax] = 0.0
        out_reversed[ax] = False
        n = s[ax, N]
        if not lateral[ax] or n < 1.0:
            continue
        s1 = abs(s[ax, E0] - s[ax, E0 + 1]) if n >= 2.0 else 0.0
        s2 = abs(s[ax, E0 + 1] - s[ax, E0 + 2]) if n >= 3.0 else 0.0
        h1 = s[ax, TE0] - s[ax, TE0 + 1] if n >= 2.0 else 0.0
        h2 = s[ax, TE0 + 1] - s[ax, TE0 + 2] if n >= 3.0 else 0.0
        partial = abs(s[ax, EXT] - s[ax, E0])
        out_lower[ax] = 0.5 * max(partial, s1)
        rise = s[ax, T_EXT] - s[ax, T_RISE]
        if (
            s[ax, DIR] != 0.0
            and s[ax, EXT] * s[ax, E0] < 0.0
            and abs(s[ax, E0]) >= 0.5 * swing_min
            and _follows(rise, s[ax, T_EXT] - s[ax, TE0], slow_rise, follow_rise)
        ):
            # a slow motion that has reversed on the far side of the reference: its
            # running extreme's distance from the reference, mid-swing
            out_lower[ax] = max(out_lower[ax], abs(s[ax, EXT]))
        # a slow motion's newest extreme, measured from the reference (the jack's nominal
        # centre): the plug follows a slow jack to within a tenth of a millimetre, while
        # an earlier extreme may be where the plug entered a displaced jack, short of the
        # jack's extreme by up to the clearance
        half = h1 if n >= 2.0 else 0.0
        # a half swing through the reference counts from an extreme of the vibration: one
        # at least half as far from the reference as the newest, or reached by a swing of
        # ``swing_min`` or more (a small vibration about a reference off the jack's centre
        # has unequal sides); a wobble of a tenth of a millimetre as the plug touched the
        # mouth, before the vibration reached it, is neither (1.0 mm at 1 Hz read 0.51 mm
        # from one at -0.12 mm); that half swing still bounds the amplitude (``out_lower``)
        before = s[ax, E0 + 2] if n >= 3.0 else s[ax, BASE]
        half_swing = (
            n >= 2.0
            and s[ax, E0] * s[ax, E0 + 1] < 0.0
            and (
                abs(s[ax, E0 + 1]) >= 0.5 * abs(s[ax, E0])
                or abs(s[ax, E0 + 1] - before) >= swing_min
            )
        )
        slow = abs(s[ax, E0]) if _follows(s[ax, R0], half, slow_rise, follow_rise) else 0.0
        if n >= 3.0 and _similar(s1, s2, regular) and _similar(h1, h2, regular):
            out_amp[ax] = max(0.25 * (s1 + s2), slow)
            out_freq[ax] = 1.0 / (h1 + h2) if h1 + h2 > 0.0 else 0.0
            out_trust[ax] = 2
        elif half_swing:
            # a swing through the reference, from an extreme of the vibration
            out_amp[ax] = max(0.5 * s1, slow)
            out_freq[ax] = 0.5 / h1 if h1 > 0.0 else 0.0
            out_trust[ax] = 1
        elif slow > 0.0:
            # the first excursion of a slow motion
            out_amp[ax] = slow
            out_freq[ax] = 0.25 / s[ax, R0]
            out_trust[ax] = 1
        first = abs(s[ax, E0] - s[ax, BASE]) if n < 2.0 else 0.0
        big = max(s1, first) >= swing_min
        steady = (
            n >= 3.0
            and min(s1, s2) >= small_swing
            and _similar(s1, s2, regular)
            and _similar(h1, h2, regular)
        )
        out_reversed[ax] = big or steady
