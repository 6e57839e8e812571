"""Force-state evaluation (the paper's section II.2): band, state S, changes H, class.

Per axis, every evaluation tick (10 ms by default):

- the band ``B = [F_exp - b, F_exp + b]`` around the expected force, with
  ``b = max(b_min, n_sigma * sigma_F)`` from the learned force covariance;
- the state ``S``: +1 when the mean force over the last ``window`` seconds is
  above the band, -1 below it, 0 (middle) inside; with hysteresis (a state is
  left only when the mean comes back past half the band) and debouncing (a
  new state counts once it has held for ``min_state_time``), so that contact
  chatter of a few milliseconds does not pass for a swing;
- ``H``: the number of state changes over the last ``history`` seconds (the
  zero-crossing rate of the force state);
- the class: **vibration** when the history holds both +1 and -1 states and
  ``H >= vibration_changes`` (the force swings through the band both ways);
  **translation** when one non-middle state has persisted for
  ``translation_hold`` seconds without any opposite state in the history
  (a lasting offset: the fixture moved); **none** otherwise;
- the class is also **vibration** on a lateral axis whose TCP motion has
  reversed (below): a two-sided motion is never a translation once it has
  reversed, whatever the force says.

Amplitude and frequency come from what the controller measures, the TCP's
deviation ``d = x_tcp - x_ref`` from its reference along the lateral axes
(:data:`LATERAL_AXES`, where the fixture's slide can move the jack; the
insertion's own push makes the deviation along z), folded at 1 kHz into
per-tick extremes so that even a 5 Hz swing is seen at its peak. A reversal
detector (:mod:`sim._swing_kernel`) confirms an extreme once the deviation
has come back from it by ``max(reversal, reversal_fraction * swing)``, while
the plug is in contact (``contact_force``; in free motion the deviation is the
arm's own tracking error); a motion
that stops without coming back (a shift) settles after ``settle`` s. What
it has seen decides the estimate and how far it is trusted:

- **trust 2** (about one period and a bit: three confirmed extremes with two
  swings, and their two half periods, that agree within ``regular``):
  amplitude = mean of the two half swings, frequency = 1 / (sum of the two
  half periods);
- **trust 1** (half a period and a bit: two extremes): amplitude = the last
  half swing, frequency = 1 / (2 half period); or, for a slow first excursion
  (it rose for ``slow_rise`` s or longer, a quarter period of <= 0.45 Hz), the
  extreme's distance from the reference (below). The rise is timed from the
  deviation's crossing of the reference, even where the plug's first contact came
  later (0.3 mm into the rise with some taught references), provided the deviation
  rose at :data:`sim._swing_kernel.PRE_CONTACT_SPEED` or faster meanwhile. The plug
  crosses its play before the jack's wall carries it, so 1 mm at 0.3 Hz (a quarter
  period of 0.83 s) rose for 0.745 s; the latch, about 2.4 s after engagement, comes
  before a whole swing at 0.33 Hz or slower, so the first excursion is all there is.
  The reference is the jack's nominal centre (off by at most the clearance), so a
  slow vibration is judged before a whole swing has been seen. A half swing counts
  only when it passes through the reference (a swing from an earlier small wobble
  to the first peak is half of nothing) from an extreme of the vibration: one at least
  half as far from the reference as the newest, or reached by a swing of
  ``swing_min`` or more (a wobble of 0.12 mm on the other side, as the plug touched
  the mouth just before the vibration reached it, made 1.0 mm at 1 Hz read 0.51 mm;
  half that swing still bounds the amplitude, so the stop is unchanged);
- **trust 0**: nothing reported yet.

A trusted amplitude is never below ``amplitude_floor`` (below): at 2-3 Hz the first
half swing can fall short by up to the play (1.0 mm at 2.5 Hz read 0.84 mm) while the
contact fit already bounds it at 0.96 mm.

At trust 1 and 2 a motion slow enough for the plug to follow the jack is judged
at least at its newest extreme's distance from the reference: the extreme rose
``slow_rise`` s or longer, or ``follow_rise`` s or longer and came at least twice
that after the extreme before (half a period: up to about 1.8 Hz). Measured over
0.5-2 Hz, seven demonstration seeds and five onset phases, such an extreme of a
1.0 mm vibration is at most 1.074 mm from the reference (2 Hz extremes that
overshoot, up to 1.13 mm, rise faster); taught from seed 9, one at 0.8 Hz read
1.104 mm, where the latch's tab pressed the plug onto the wall the jack was moving
towards (a run that stops). A margin of 0.025 mm on these distances removed that stop
but left 1.2 mm met at a displaced jack at 0.2 Hz unstopped before the latch (its
extreme read 1.107 mm): one extreme cannot resolve the band better than that. The
extreme before may be where the plug entered a jack already displaced (the slide
started before the plug arrived), or one near the mouth, where the plug lags the
jack by 0.25 mm: the half swing from it falls short (1.2 mm read 1.04-1.07 mm at
0.2 Hz, 1.05 mm at 1 Hz).

Whatever the trust, half the largest swing seen since the last extreme is a
certain lower bound of the amplitude (``amplitude_floor``), so a growing or
first vibration is judged mid-swing; so is, for a motion that reversed on the
far side of the reference and is slow enough (as above, with the running
extreme), that extreme's distance from the reference (a shift never reversed:
it is not judged so).

The latch's click moves the plug to a new seat in the jack (up to the play
across): :meth:`ForceStateEvaluator.reseat` then forgets the swings and the wall
samples (a swing across the click is not the fixture's alone); the new seat is off
the old one, so from then on the distances from the reference are not used.

An axis whose motion has reversed stays a vibration for the rest of the run (also
after its tracker settled or was reseated): a two-sided motion is never a
translation once it has reversed.

The swings ride on the plug, which has play in the jack (0.2 mm clearance per
side, and a little tilt): from 0.2 to 1 Hz the expected force holds it against
one wall and it moves with the fixture to within about 0.1 mm; from 2 to 5 Hz
each wall's impact launches it and it floats near the swing's peaks, so its
extremes miss the jack's by up to the play (a 1.2 mm vibration at 3 Hz shows a
first half swing of 1.05 mm, 1.0 mm at 4 Hz reads up to 1.09 mm).

So a second estimate uses only the samples taken while the plug touches a side
wall (a force along the axis above a threshold, its sign naming the wall): there
the plug sits at the jack's position plus that wall's fixed gap. A sinusoid with
one free offset per wall is fitted to those samples (every 1 kHz sample a point,
forgetting older ones over ``fit_memory`` periods, at least ``fit_memory_min`` s)
over a grid of frequencies (:mod:`sim._contact_kernel`); the gaps need not be
known. Two bands are fitted side by side:

- ``fit_min_hz``-``fit_max_hz`` (1.8-6 Hz), points above ``fit_force``: at 2-5 Hz a
  wall's contact is often an impact of 10-20 ms that launches the plug; every sample
  of it is a point (one point per tick made one or two of it, too few in the first
  period for a bound within 0.1 mm);
- ``low_fit_min_hz``-``low_fit_max_hz`` (1.3-2.6 Hz), points above ``low_fit_force``
  (1 N): at 1.4-2 Hz the plug is dragged by one wall, then the other, and its half
  swing falls short of the jack's by up to the play (1.2 mm at 1.75 Hz read 1.096 mm
  after the first half period); the latch's tab, a spring on one side, pushes it with
  0.3-0.8 N at no fixed gap, so those samples are left out. Its first contacts leave
  the frequency open (1.0 mm at 1.5 Hz fitted best at 1.41 Hz as 1.16 mm): its bound
  holds for every grid frequency whose residual is within ``low_fit_ratio`` of the
  best's.

A band needs wall contacts on both sides (``fit_points`` points in all), a residual
below ``fit_rms``, no frequency it cannot rule out at an edge of its grid, and an
amplitude no larger than half the deviation's swing over the last period plus
``clearance``. Its amplitude minus ``fit_k`` standard deviations (the residual
floored at ``fit_sigma``) raises ``amplitude_floor``. Measured over 0.2-5 Hz (16
frequencies), seven demonstration seeds and five onset phases
(``scripts/stop_table.py``), the bound for 1.0 mm reaches 1.081 mm at most; with
the second band 1.2 mm at 1.25-1.75 Hz stops within 0.95 periods (up to 1.33
before). When the play shifts within the first period (right after engagement, at
2-3 Hz, the gaps change by up to 0.1 mm as the plug goes deeper) the residual can
stay high and the fit is not trusted. Taught from seeds 7-13 (five onset phases, the
same frequencies) one 1.0 mm case stops on the fit: at 4.5 Hz with a 1.0 rad lead the
jack's chamfer swung against the approaching plug before it entered, and those
contacts are at no fixed gap (1.13 mm).

A dragged plug can lag the jack at both extremes with little force on it: taught from
seed 9, 1.2 mm at 1 Hz met with a 3.2 rad lead, the plug sat 0.13-0.19 mm inside the
jack's extremes with under 0.3 N (below both bands' thresholds), so the first period
read 1.02-1.08 mm. The README lists what the stop table measures.

The safety stop acts on trust >= 1 estimates, and on the floor, above
``amplitude_limit + amplitude_margin / 2``: the resolution band is
``[amplitude_limit, amplitude_limit + amplitude_margin]`` (1.0-1.2 mm by
default): never a stop at or below 1.0 mm, a stop at or above 1.2 mm.

Forces are the environment's force on the plug [N], base frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim._admittance_kernel import assess_core, push_window
from sim._contact_kernel import ContactFit, fold_step
from sim._swing_kernel import (
    N_STATE,
    fold_deviation,
    forget_swings,
    reset_extremes,
    swing_estimate,
    swing_tick,
)
from sim.evaluation_config import EvaluationConfig

NONE, TRANSLATION, VIBRATION = 0, 1, 2
CLASS_NAMES = ("none", "translation", "vibration")
#: The evaluation's axes along which the fixture can move the jack (x, y: across the
#: opening and along the slide; not the insertion axis z). The one place that says which
#: deviation is the fixture's motion.
LATERAL_AXES = (True, True, False)


@dataclass(frozen=True, kw_only=True)
class Assessment:
    """The evaluation at one tick.

    Attributes:
        state: (3,) S per axis (-1, 0, +1). changes: (3,) H per axis.
        axis_class: (3,) class per axis (0 none, 1 translation, 2 vibration).
        classification: overall class name (vibration > translation > none).
        amplitude: (3,) vibration amplitude estimate per axis [m] (0 unless vibration).
        frequency: (3,) vibration frequency estimate per axis [Hz] (0 unless vibration).
        trust: (3,) how much of the swing the estimates have seen (0, 1, 2; module
            docstring); the safety stop acts on trust >= 1.
        amplitude_floor: (3,) a certain lower bound of the amplitude [m]: half the
            largest swing seen since the last extreme (the stop acts on it too).
        mean_force: (3,) windowed mean force [N]. band: (3,) band half-width [N].
    """

    state: np.ndarray
    changes: np.ndarray
    axis_class: np.ndarray
    classification: str
    amplitude: np.ndarray
    frequency: np.ndarray
    trust: np.ndarray
    amplitude_floor: np.ndarray
    mean_force: np.ndarray
    band: np.ndarray


class ForceStateEvaluator:
    """Streams forces and deviations at the control rate; assesses them every tick.

    Everything it is given is in the base frame; it evaluates along ``axes`` (3, 3), a
    rotation whose columns are its axes in the base frame: the jack frame's
    (``R_base_jack``, :meth:`sim.cell.Cell.jack_frame`), so that a vibration along a
    yawed jack's slide is judged along the slide, at its full amplitude (not split
    between base x and y); None: the base axes (a jack at yaw 0). Every per-axis figure
    of an :class:`Assessment` is along these axes.
    """

    def __init__(self, config: EvaluationConfig, dt: float, axes: np.ndarray | None = None) -> None:
        self.config = config
        self.dt = dt
        rot = np.eye(3) if axes is None else np.asarray(axes, dtype=np.float64)
        #: (3, 3) base frame -> the evaluation's axes (the rows are the axes)
        self.rt = np.ascontiguousarray(rot.T)
        self._rt2 = self.rt * self.rt
        self._w = max(1, round(config.window / dt))
        self._forces = np.zeros((self._w, 3))
        self._ring = np.zeros(2, dtype=np.int64)  # write index, samples held
        self._peak = np.zeros(2)  # largest |F| since the last tick, and overall [N]
        self._n_hist = max(2, round(config.history / config.period))
        self._states = np.zeros((self._n_hist, 3), dtype=np.int8)
        self._ticks = 0
        self._hold = np.zeros(3)
        self._band_min = np.asarray(config.band_min, dtype=np.float64)
        self._raw = np.zeros(3, dtype=np.int8)
        self._cand = np.zeros(3, dtype=np.int8)
        self._cand_time = np.zeros(3, dtype=np.int64)
        self._state = np.zeros(3, dtype=np.int8)
        self._min_ticks = max(1, round(config.min_state_time / config.period))
        self.lateral = np.asarray(LATERAL_AXES, dtype=np.bool_)
        self.extremes = np.zeros((4, 3))  # per-tick deviation max, t, min, t [m, s]
        reset_extremes(self.extremes)
        self._swing = np.zeros((3, N_STATE))
        self._base_alpha = 1.0 - math.exp(-config.period / 0.5)
        self._t_contact = -math.inf
        self._slow_rise, self._follow_rise = config.slow_rise, config.follow_rise
        #: per axis: the motion has reversed (two-sided) at some tick of this run
        self.reversed = np.zeros(3, dtype=np.bool_)
        #: the wall-contact fit; ``fit.contacts``: this tick's sums of the deviation in
        #: contact with either wall (filled at the control rate by ``fold_step``)
        self.fit = ContactFit(config)
        self._fit_on = True

    def push(self, force: np.ndarray) -> None:
        """Add one control-rate force sample (3,) [N] (compiled; about a microsecond)."""
        push_window(self._forces, self._ring, force, self._peak, self.rt)

    def fold(self, tcp: np.ndarray, x_ref: np.ndarray, t: float) -> None:
        """Add one control-rate TCP position and its reference (3,) [m] at ``t`` [s],
        with the force last pushed (the contact fit's wall samples)."""
        last_base = self.rt.T @ self._forces[(int(self._ring[0]) - 1) % self._w]
        fit = self.fit
        fold_step(
            tcp, x_ref, last_base, t, self.extremes, fit.contacts, self.lateral, fit.forces, self.rt
        )

    def reseat(self, deviation: np.ndarray) -> None:
        """Forget the swings and wall samples seen so far, the trackers going quiet at the
        TCP's deviation (3,) [m] (base frame): the latch's click moves the plug to a new
        seat in the jack, up to the play across, so that a swing from an extreme before
        it to one after it is not the fixture's alone (1.0 mm at 0.5 Hz read 1.10 mm).
        The contact fit stops for the rest of the run: the latched tab holds the plug,
        so its contacts are no longer at the walls' gaps (fitted on, 1.0 mm at 4 Hz read
        1.11 mm after the latch)."""
        forget_swings(self._swing, self.rt @ deviation, self.lateral)
        self.fit.reset()
        self._fit_on = False
        # the new seat is off the old one: the reference is no longer the jack's centre
        self._slow_rise = self._follow_rise = math.inf

    def take_tick_peak(self) -> float:
        """Largest |F| [N] among the control-rate samples since the last call."""
        p = float(self._peak[0])
        self._peak[0] = 0.0
        return p

    @property
    def peak(self) -> float:
        """Largest |F| [N] among all control-rate samples pushed so far."""
        return float(self._peak[1])

    def assess(
        self, t: float, f_exp: np.ndarray, f_sigma: np.ndarray, deviation: np.ndarray
    ) -> Assessment:
        """Evaluate at time ``t`` [s] given the expected force (3,) [N], its standard
        deviation (3,) [N] and the TCP's deviation from its reference (3,) [m] (used
        when no control-rate deviation was folded in since the last tick), base frame."""
        cfg = self.config
        f_exp = self.rt @ f_exp
        f_sigma = np.sqrt(self._rt2 @ (f_sigma * f_sigma))  # per axis, as if independent
        mean, band = np.empty(3), np.empty(3)
        prev = np.empty(3, dtype=np.int8)
        changes = np.empty(3, dtype=np.int64)
        axis_class = np.empty(3, dtype=np.int64)
        assess_core(
            self._forces,
            int(self._ring[1]),
            f_exp,
            f_sigma,
            self._band_min,
            cfg.band_sigma,
            self._raw,
            self._cand,
            self._cand_time,
            self._state,
            self._min_ticks,
            self._states,
            self._ticks,
            self._hold,
            cfg.period,
            cfg.translation_hold,
            cfg.vibration_changes,
            mean,
            band,
            prev,
            changes,
            axis_class,
        )
        self._ticks += 1
        ext = self.extremes
        if ext[2, 0] > ext[0, 0] and ext[2, 1] > ext[0, 1]:  # nothing folded this tick
            fold_deviation(deviation, np.zeros(3), t, ext, self.lateral, self.rt)
        if self._peak[0] >= cfg.contact_force:
            self._t_contact = t
        swing_tick(
            self._swing,
            ext,
            t,
            self.lateral,
            cfg.reversal,
            cfg.reversal_fraction,
            cfg.settle,
            self._base_alpha,
            t - self._t_contact <= cfg.contact_hold,
        )
        fit_lower = self.fit.tick(ext, self.lateral) if self._fit_on else self.fit.lower
        reset_extremes(ext)
        amp, freq = np.empty(3), np.empty(3)
        trust = np.empty(3, dtype=np.int64)
        lower = np.empty(3)
        reversed_ = np.empty(3, dtype=np.bool_)
        swing_estimate(
            self._swing,
            self.lateral,
            self._slow_rise,
            self._follow_rise,
            cfg.swing_min,
            cfg.small_swing,
            cfg.regular,
            amp,
            freq,
            trust,
            lower,
            reversed_,
        )
        self.reversed |= reversed_  # once two-sided, never a translation again
        axis_class[self.reversed] = VIBRATION
        np.maximum(lower, fit_lower, out=lower)
        np.maximum(amp, lower, out=amp, where=trust >= 1)  # an estimate above its bound
        quiet = axis_class != VIBRATION
        amp[quiet], freq[quiet], trust[quiet], lower[quiet] = 0.0, 0.0, 0, 0.0
        return Assessment(
            state=self._state.copy(),
            changes=changes,
            axis_class=axis_class,
            classification=CLASS_NAMES[int(axis_class.max())],
            amplitude=amp,
            frequency=freq,
            trust=trust,
            amplitude_floor=lower,
            mean_force=mean,
            band=band,
        )
