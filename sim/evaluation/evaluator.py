"""The force-state evaluation (the paper's section II.2) and the vibration's estimate.

:class:`ForceStateEvaluator` streams forces and deviations at the control rate and
assesses them every tick (10 ms by default). Each piece is a module of its own that
opens with the fact it relies on:

- :mod:`sim.evaluation.force_state`: band, state S, changes H, class per axis;
- :mod:`sim.evaluation.swing`: the swing tracker, confirmed extremes of the deviation;
- :mod:`sim.evaluation.estimate`: amplitude, frequency, trust and the certain lower
  bound from the tracker, composing :mod:`~sim.evaluation.floor`,
  :mod:`~sim.evaluation.regular`, :mod:`~sim.evaluation.half_swing`,
  :mod:`~sim.evaluation.follow` and :mod:`~sim.evaluation.two_sided`;
- :mod:`sim.evaluation.contact_fit`: a second lower bound from the wall contacts;
- :meth:`ForceStateEvaluator.reseat`: the latch's click;
- :mod:`sim.evaluation.stop`: the safety stop that acts on them.

An axis is a vibration when its force state says so, or once its motion has reversed
(two-sided, for the rest of the run); amplitude, frequency, trust and the floor are
reported on vibrating axes only. ``docs/evaluation.md`` has the measurements.

Forces are the environment's force on the part [N], base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.evaluation._step_kernel import (
    N_LATERAL,
    fold_deviation,
    fold_step,
    push_window,
    reset_extremes,
)
from sim.evaluation.config import EvaluationConfig
from sim.evaluation.contact_fit import ContactFit
from sim.evaluation.estimate import Estimate, EstimateParams, swing_tick
from sim.evaluation.force_state import (
    VIBRATION,
    ForceStateOut,
    ForceStateParams,
    ForceStates,
    force_state_tick,
)
from sim.evaluation.swing import SwingParams, SwingTrack, forget_swings

__all__ = ["CLASS_NAMES", "N_LATERAL", "Assessment", "ForceStateEvaluator"]

CLASS_NAMES = ("none", "translation", "vibration")


@dataclass(frozen=True, kw_only=True)
class Assessment:
    """The evaluation at one tick.

    Attributes:
        state: (3,) S per axis (-1, 0, +1). changes: (3,) H per axis.
        axis_class: (3,) class per axis (0 none, 1 translation, 2 vibration).
        classification: overall class name (vibration > translation > none).
        amplitude: (3,) vibration amplitude estimate per axis [m] (0 unless vibration).
        frequency: (3,) vibration frequency estimate per axis [Hz] (0 unless vibration).
        trust: (3,) how much of the swing the estimates have seen (0, 1, 2); the safety
            stop acts on trust >= 1.
        amplitude_floor: (3,) a certain lower bound of the amplitude [m] (the stop acts
            on it too).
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

    ``config`` is resolved against the cell (:meth:`EvaluationConfig.resolved`: the
    part's clearance). Everything it is given is in the base frame; it evaluates along
    ``axes`` (3, 3), a rotation whose columns are its axes in the base frame: the jack
    frame's (``R_base_jack``, :meth:`sim.cell.core.Cell.jack_frame`), so that a vibration
    along a yawed jack's slide is judged along the slide, at its full amplitude; None: the
    base axes. Every per-axis figure of an :class:`Assessment` is along these axes.
    """

    def __init__(self, config: EvaluationConfig, dt: float, axes: np.ndarray | None = None) -> None:
        self.config = config
        self.dt = dt
        rot = np.eye(3) if axes is None else np.asarray(axes, dtype=np.float64)
        #: (3, 3) base frame -> the evaluation's axes (the rows are the axes)
        self.rt = np.ascontiguousarray(rot.T)
        self._rt2 = self.rt * self.rt
        w = max(1, round(config.window / dt))
        self._forces = np.zeros((w, 3))
        self._ring = np.zeros(2, dtype=np.int64)  # write index, samples held
        self._peak = np.zeros(2)  # largest |F| since the last tick, and overall [N]
        self._states = ForceStates.empty(max(2, round(config.history / config.period)))
        self._state_params = ForceStateParams.of(config)
        self._state_out = ForceStateOut.empty()
        #: (8, 3) the tick's deviation max, its time, min, its time [m, s], and the
        #: walls' pushes along each axis [N] (``fold_step``)
        self.extremes = np.zeros((8, 3))
        reset_extremes(self.extremes)
        self.swing = SwingTrack.empty()
        self._swing_params = SwingParams.of(config)
        self._estimate_params = EstimateParams.of(config)
        self._estimate = Estimate.empty()
        self._t_contact = -np.inf
        #: per axis: the motion has reversed (two-sided) at some tick of this run
        self.reversed = np.zeros(3, dtype=np.bool_)
        #: the wall-contact fit; ``fit.state.walls``: this tick's wall points (filled at
        #: the control rate by ``fold_step``)
        self.fit = ContactFit(config)
        #: the friction coefficient that tells a wall's push from friction (``fold_step``)
        self.mu = float(config.wall_friction)
        self._fit_on = True

    def push(self, force: np.ndarray) -> None:
        """Add one control-rate force sample (3,) [N] (compiled; about a microsecond)."""
        push_window(self._forces, self._ring, force, self._peak, self.rt)

    def fold(self, tcp: np.ndarray, x_ref: np.ndarray, t: float) -> None:
        """Add one control-rate TCP position and its reference (3,) [m] at ``t`` [s],
        with the force last pushed (the contact fit's wall samples)."""
        last = self.rt.T @ self._forces[(int(self._ring[0]) - 1) % self._forces.shape[0]]
        self.step(last, tcp, x_ref, t, push=False)

    def step(
        self, force: np.ndarray, tcp: np.ndarray, x_ref: np.ndarray, t: float, *, push: bool = True
    ) -> None:
        """One control step: the force (3,) [N] (pushed unless ``push`` is False), the TCP
        position and its reference (3,) [m] at ``t`` [s], as the run's control loop feeds
        them (:func:`~sim.evaluation._step_kernel.fold_step`)."""
        if push:
            self.push(force)
        fit = self.fit
        fold_step(
            tcp, x_ref, force, t, self.extremes, fit.state.walls, fit.wall_force, self.rt, self.mu
        )

    def reseat(self, deviation: np.ndarray) -> None:
        """The latch's click at the TCP's deviation (3,) [m] (base frame).

        The invariant: the click moves the part to a new seat in the hole, up to the play
        across, so a swing from an extreme before it to one after it is not the fixture's
        alone: the trackers forget their swings and go quiet there. The latched tab then
        holds the part, so its wall contacts are no longer at the walls' gaps: the contact
        fit stops for the rest of the run. And the new seat is off the old one, so the
        reference is no longer the jack's centre: the slow-motion rules, which measure
        from it, are off (:mod:`sim.evaluation.follow`)."""
        forget_swings(self.swing, self.rt @ deviation)
        self.fit.reset()
        self._fit_on = False
        self._estimate_params = self._estimate_params._replace(slow_rise=np.inf, follow_rise=np.inf)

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
        self,
        t: float,
        f_exp: np.ndarray,
        f_sigma: np.ndarray,
        deviation: np.ndarray,
        *,
        spring: bool = False,
    ) -> Assessment:
        """Evaluate at time ``t`` [s] given the expected force (3,) [N], its standard
        deviation (3,) [N] and the TCP's deviation from its reference (3,) [m] (used
        when no control-rate deviation was folded in since the last tick), base frame.
        ``spring``: a spring in the hole (a detent's ridge, a latch's tab) touched the
        part this tick: it holds the part inward of the wall, so a push from behind
        places it at no wall's gap (a hit ahead still bounds the hole's extreme,
        :mod:`sim.evaluation.drag`)."""
        cfg = self.config
        f_exp = self.rt @ f_exp
        f_sigma = np.sqrt(self._rt2 @ (f_sigma * f_sigma))  # per axis, as if independent
        out = self._state_out
        force_state_tick(
            self._forces,
            int(self._ring[1]),
            f_exp,
            f_sigma,
            self._states,
            self._state_params,
            out,
        )
        ext = self.extremes
        if ext[2, 0] > ext[0, 0] and ext[2, 1] > ext[0, 1]:  # nothing folded this tick
            fold_deviation(deviation, np.zeros(3), t, ext, self.rt)
        if spring:
            ext[4:6] = 0.0
        if self._peak[0] >= cfg.contact_force:
            self._t_contact = t
        est = self._estimate
        active = bool(t - self._t_contact <= cfg.contact_hold)
        swing_tick(self.swing, self._swing_params, self._estimate_params, ext, t, active, est)
        fit_floor = self.fit.tick(ext) if self._fit_on else self.fit.out.amplitude_floor
        reset_extremes(ext)
        self.reversed |= est.reversed  # once two-sided, never a translation again
        axis_class = out.axis_class.copy()
        axis_class[self.reversed] = VIBRATION
        floor = np.maximum(est.amplitude_floor, fit_floor)
        amp = est.amplitude.copy()
        trust = est.trust.copy()
        np.maximum(amp, floor, out=amp, where=trust >= 1)  # an estimate above its bound
        freq = est.frequency.copy()
        quiet = axis_class != VIBRATION
        amp[quiet], freq[quiet], trust[quiet], floor[quiet] = 0.0, 0.0, 0, 0.0
        return Assessment(
            state=self._states.state.copy(),
            changes=out.changes.copy(),
            axis_class=axis_class,
            classification=CLASS_NAMES[int(axis_class.max())],
            amplitude=amp,
            frequency=freq,
            trust=trust,
            amplitude_floor=floor,
            mean_force=out.mean.copy(),
            band=out.band.copy(),
        )
