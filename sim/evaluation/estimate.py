"""The vibration's amplitude, frequency and trust per axis, from the swing tracker.

Each rule lives in its own module and states the fact it relies on; this one composes
them, per lateral axis, once per tick:

- the certain lower bound, ``amplitude_floor`` (:mod:`sim.evaluation.floor`), raised
  for a slow motion mid-swing (:mod:`sim.evaluation.follow`);
- each swing from wall to wall with the play it left out (:mod:`sim.evaluation.drag`);
- trust 2, regular swings (:mod:`sim.evaluation.regular`), else trust 1, a half swing
  through the reference (:mod:`sim.evaluation.half_swing`), else trust 1, the first
  excursion of a slow motion; a slow motion's newest extreme is judged at least at its
  distance from the reference (:mod:`sim.evaluation.follow`);
- the two-sided flag (:mod:`sim.evaluation.two_sided`).

The evaluator then raises the floor by the contact fit's (:mod:`sim.evaluation.contact_fit`)
and keeps a trusted amplitude never below the floor.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sim.evaluation._jit import kernel
from sim.evaluation._step_kernel import N_LATERAL
from sim.evaluation.config import EvaluationConfig, params_of
from sim.evaluation.drag import confirmed_gap, running_gap, swing_gaps
from sim.evaluation.floor import half_swing_floor, last_swing
from sim.evaluation.follow import mid_swing_distance, reference_distance
from sim.evaluation.half_swing import through_reference
from sim.evaluation.regular import regular_swings
from sim.evaluation.swing import SwingParams, SwingTrack, track
from sim.evaluation.two_sided import two_sided

__all__ = ["Estimate", "EstimateParams", "swing_tick"]


class EstimateParams(NamedTuple):
    """The estimate's thresholds (:class:`EvaluationConfig` fields, [m] and [s]);
    ``slow_rise`` and ``follow_rise`` are infinite after the latch's click; ``drag_force``
    [N] and the ``play`` across the opening [m] (0 while the clearance is not known)."""

    swing_min: float
    small_swing: float
    regular: float
    extreme_ratio: float
    slow_rise: float
    follow_rise: float
    drag_force: float
    play: float

    @classmethod
    def of(cls, c: EvaluationConfig) -> EstimateParams:
        play = 0.0 if c.clearance is None else 2.0 * c.clearance
        return params_of(cls, c, drag_force=c.wall_drag_force, play=play)


class Estimate(NamedTuple):
    """Per axis (3,): amplitude [m], frequency [Hz], trust (0, 1, 2), the certain lower
    bound ``amplitude_floor`` [m], and whether the motion has reversed."""

    amplitude: np.ndarray
    frequency: np.ndarray
    trust: np.ndarray
    amplitude_floor: np.ndarray
    reversed: np.ndarray

    @classmethod
    def empty(cls) -> Estimate:
        return cls(
            np.zeros(3), np.zeros(3), np.zeros(3, np.int64), np.zeros(3), np.zeros(3, np.bool_)
        )


@kernel
def _estimate_axis(s: SwingTrack, p: EstimateParams, out: Estimate, ax: int) -> None:
    n = s.n_confirmed[ax]
    if n < 1.0:
        return
    floor = half_swing_floor(s, ax, p.drag_force, p.play)
    mid = mid_swing_distance(s, ax, p.swing_min, p.slow_rise, p.follow_rise)
    if mid > 0.0:
        mid += running_gap(s, ax, p.drag_force, p.play)
    out.amplitude_floor[ax] = max(floor, mid)
    slow = reference_distance(s, ax, p.slow_rise, p.follow_rise)
    if slow > 0.0:
        slow += confirmed_gap(s, ax, 0, p.drag_force, p.play)
    regular, s1, s2, period = regular_swings(s, ax, p.regular)
    if regular:
        walls = swing_gaps(s, ax, 0, p.drag_force, p.play)
        walls += swing_gaps(s, ax, 1, p.drag_force, p.play)
        out.amplitude[ax] = max(0.25 * (s1 + s2 + walls), slow)
        out.frequency[ax] = 1.0 / period if period > 0.0 else 0.0
        out.trust[ax] = 2
    elif through_reference(s, ax, p.swing_min, p.extreme_ratio):
        half = s.t_confirmed[ax, 0] - s.t_confirmed[ax, 1]
        swing = last_swing(s, ax) + swing_gaps(s, ax, 0, p.drag_force, p.play)
        out.amplitude[ax] = max(0.5 * swing, slow)
        out.frequency[ax] = 0.5 / half if half > 0.0 else 0.0
        out.trust[ax] = 1
    elif slow > 0.0:
        out.amplitude[ax] = slow
        out.frequency[ax] = 0.25 / s.rise[ax, 0]
        out.trust[ax] = 1
    out.reversed[ax] = two_sided(s, ax, p.swing_min, p.small_swing, p.regular)


@kernel
def swing_tick(
    s: SwingTrack,
    sp: SwingParams,
    p: EstimateParams,
    ext: np.ndarray,
    t: float,
    active: bool,
    out: Estimate,
) -> None:
    """Advance the tracker by the tick's extremes ``ext`` (4, 3) at ``t`` [s] (``active``:
    the part touched something within ``contact_hold`` s), then estimate into ``out``."""
    track(s, sp, ext, t, active)
    for ax in range(3):
        out.amplitude[ax] = 0.0
        out.frequency[ax] = 0.0
        out.trust[ax] = 0
        out.amplitude_floor[ax] = 0.0
        out.reversed[ax] = False
    for ax in range(N_LATERAL):
        _estimate_axis(s, p, out, ax)
