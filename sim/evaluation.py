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
- vibration frequency: ``1 / (2 T_half)`` with ``T_half`` the median time
  between entries into opposite states (+1 then -1, or -1 then +1);
- vibration amplitude: sqrt(2) times the RMS deviation of the TCP from its
  reference over the last one or two whole periods, after removing its
  linear trend (the slow lag of the insertion itself): what the fixture made
  the plug move. With the plug in the jack this underestimates the fixture's
  own amplitude by at most the clearance (0.2 mm per side).

Forces are the environment's force on the plug [N], base frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim._admittance_kernel import assess_core, push_window
from sim.errors import InvalidParameter

NONE, TRANSLATION, VIBRATION = 0, 1, 2
CLASS_NAMES = ("none", "translation", "vibration")


@dataclass(frozen=True, kw_only=True)
class EvaluationConfig:
    """Parameters of the force-state evaluation.

    Attributes:
        band_min: (3,) smallest band half-width per axis [N].
        band_sigma: band half-width in standard deviations of the expected force.
        window: sliding window for the mean force [s].
        history: span over which H counts state changes [s].
        period: evaluation tick [s].
        vibration_changes: H at or above which swings count as vibration.
        translation_hold: how long a one-sided state must last to be translation [s].
        amplitude_limit: vibration amplitude that stops the run [m] (paper: 1 mm).
        amplitude_margin: the estimator's resolution [m]: a run stops once the estimate
            exceeds ``amplitude_limit + amplitude_margin``. The default is the jack's
            clearance (0.2 mm), by which the estimate can be off either way.
        force_limit: force magnitude that stops the run [N].
    """

    band_min: tuple[float, float, float] = (0.15, 0.15, 1.0)
    band_sigma: float = 0.0
    window: float = 0.05
    history: float = 2.0
    period: float = 0.01
    vibration_changes: int = 3
    min_state_time: float = 0.05
    translation_hold: float = 0.3
    amplitude_limit: float = 0.001
    amplitude_margin: float = 0.0002
    force_limit: float = 25.0

    def __post_init__(self) -> None:
        b = np.asarray(self.band_min, dtype=np.float64)
        if b.shape != (3,) or not np.all(np.isfinite(b)) or np.any(b <= 0) or np.any(b > 50):
            raise InvalidParameter(f"band_min must be 3 values in (0, 50] N, got {self.band_min}")
        checks = {
            "band_sigma": (self.band_sigma, 0.0, 10.0),
            "window": (self.window, 1e-3, 1.0),
            "history": (self.history, 0.1, 10.0),
            "period": (self.period, 1e-3, 0.1),
            "translation_hold": (self.translation_hold, 0.0, 5.0),
            "min_state_time": (self.min_state_time, 0.0, 1.0),
            "amplitude_limit": (self.amplitude_limit, 1e-5, 0.01),
            "amplitude_margin": (self.amplitude_margin, 0.0, 0.005),
            "force_limit": (self.force_limit, 1.0, 200.0),
        }
        for name, (v, lo, hi) in checks.items():
            if not (isinstance(v, int | float) and math.isfinite(v) and lo <= v <= hi):
                raise InvalidParameter(f"{name} must be within [{lo:g}, {hi:g}], got {v}")
        if self.window > self.history:
            raise InvalidParameter("window must not be longer than history")
        if not 1 <= self.vibration_changes <= 100:
            raise InvalidParameter(
                f"vibration_changes must be within [1, 100], got {self.vibration_changes}"
            )


@dataclass(frozen=True, kw_only=True)
class Assessment:
    """The evaluation at one tick.

    Attributes:
        state: (3,) S per axis (-1, 0, +1). changes: (3,) H per axis.
        axis_class: (3,) class per axis (0 none, 1 translation, 2 vibration).
        classification: overall class name (vibration > translation > none).
        amplitude: (3,) vibration amplitude estimate per axis [m] (0 unless vibration).
        frequency: (3,) vibration frequency estimate per axis [Hz] (0 unless vibration).
        mean_force: (3,) windowed mean force [N]. band: (3,) band half-width [N].
    """

    state: np.ndarray
    changes: np.ndarray
    axis_class: np.ndarray
    classification: str
    amplitude: np.ndarray
    frequency: np.ndarray
    mean_force: np.ndarray
    band: np.ndarray


class ForceStateEvaluator:
    """Streams forces at the control rate and assesses them at the evaluation rate."""

    def __init__(self, config: EvaluationConfig, dt: float) -> None:
        self.config = config
        self.dt = dt
        self._w = max(1, round(config.window / dt))
        self._forces = np.zeros((self._w, 3))
        self._ring = np.zeros(2, dtype=np.int64)  # write index, samples held
        self._peak = np.zeros(2)  # largest |F| since the last tick, and overall [N]
        self._n_hist = max(2, round(config.history / config.period))
        self._states = np.zeros((self._n_hist, 3), dtype=np.int8)
        self._dev = np.zeros((self._n_hist, 3))
        self._ticks = 0
        self._hold = np.zeros(3)
        self._entries: list[list[tuple[float, int]]] = [[], [], []]  # (t, +-1) per axis
        self._band_min = np.asarray(config.band_min, dtype=np.float64)
        self._raw = np.zeros(3, dtype=np.int8)
        self._cand = np.zeros(3, dtype=np.int8)
        self._cand_time = np.zeros(3, dtype=np.int64)
        self._state = np.zeros(3, dtype=np.int8)
        self._min_ticks = max(1, round(config.min_state_time / config.period))

    def push(self, force: np.ndarray) -> None:
        """Add one control-rate force sample (3,) [N] (compiled; about a microsecond)."""
        push_window(self._forces, self._ring, force, self._peak)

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
        deviation (3,) [N] and the TCP's deviation from its reference (3,) [m]."""
        cfg = self.config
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
            self._dev,
            deviation,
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
        s = self._state.copy()
        for ax in np.flatnonzero((s != 0) & (s != prev)):
            entries = self._entries[ax]
            entries.append((t, int(s[ax])))
            del entries[:-9]
        self._ticks += 1
        n = min(self._ticks, self._n_hist)
        vib = axis_class == VIBRATION
        order = (np.arange(n) + (self._ticks - n)) % self._n_hist if vib.any() else None
        freq = np.zeros(3)
        amp = np.zeros(3)
        for ax in (int(a) for a in np.flatnonzero(vib)):
            assert order is not None
            freq[ax] = self._frequency(ax, t)
            amp[ax] = self._amplitude(order, n, ax, freq[ax])
        overall = int(axis_class.max())
        return Assessment(
            state=s,
            changes=changes,
            axis_class=axis_class,
            classification=CLASS_NAMES[overall],
            amplitude=amp,
            frequency=freq,
            mean_force=mean,
            band=band,
        )

    def _amplitude(self, order: np.ndarray, n: int, ax: int, freq: float) -> float:
        """sqrt(2) x RMS of the detrended deviation over whole periods (at least one)."""
        cfg = self.config
        per = round(1.0 / (freq * cfg.period)) if freq > 0 else n
        periods = max(1, min(n // max(per, 1), 2))
        m = max(3, min(n, periods * per))
        dev = self._dev[order[-m:], ax]
        x = np.arange(m, dtype=np.float64)
        slope, icpt = np.polyfit(x, dev, 1)
        resid = dev - (slope * x + icpt)
        return float(np.sqrt(2.0) * resid.std())

    def _frequency(self, ax: int, t: float) -> float:
        """1 / (2 x median half-period) between entries into opposite states."""
        recent = [e for e in self._entries[ax] if t - e[0] <= 2.0 * self.config.history]
        halves = [b[0] - a[0] for a, b in zip(recent, recent[1:], strict=False) if a[1] != b[1]]
        if not halves:
            return 0.0
        return float(1.0 / (2.0 * np.median(halves)))
