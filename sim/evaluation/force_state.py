"""The force state of the paper's section II.2: band, state S, its changes H, the class.

Per axis, every evaluation tick, the mean force over the last ``window`` seconds against
the band ``[F_exp - b, F_exp + b]``, ``b = max(band_min, band_sigma * sigma_F)``: S is +1
above it, -1 below, 0 inside, with hysteresis (a state is left only when the mean comes
back past half the band) and debouncing (a new state counts once it has held
``min_state_time``). H counts the changes of S over the last ``history`` seconds.

The invariant: a vibrating fixture pushes the part against one wall, then the other, so
the contact force swings through the band both ways (the history holds +1 and -1 and
``H >= vibration_changes``: vibration); a shifted fixture holds it against one wall (one
non-middle state for ``translation_hold`` with no opposite state: translation). Contact
chatter lasts milliseconds, under the debounce.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sim.evaluation._jit import kernel
from sim.evaluation.config import EvaluationConfig, params_of

__all__ = ["ForceStateOut", "ForceStateParams", "ForceStates", "force_state_tick"]

NONE, TRANSLATION, VIBRATION = 0, 1, 2


class ForceStates(NamedTuple):
    """Per axis (3,) unless said: the raw (undebounced) state, the candidate state and
    how many ticks it has held, the debounced state S, how long a non-middle S has held
    [s]; ``history`` (n_hist, 3) S per tick (a ring), ``ticks`` (1,) ticks so far."""

    raw: np.ndarray
    candidate: np.ndarray
    candidate_ticks: np.ndarray
    state: np.ndarray
    held: np.ndarray
    history: np.ndarray
    ticks: np.ndarray

    @classmethod
    def empty(cls, n_hist: int) -> ForceStates:
        i8 = np.int8
        return cls(
            raw=np.zeros(3, dtype=i8),
            candidate=np.zeros(3, dtype=i8),
            candidate_ticks=np.zeros(3, dtype=np.int64),
            state=np.zeros(3, dtype=i8),
            held=np.zeros(3),
            history=np.zeros((n_hist, 3), dtype=i8),
            ticks=np.zeros(1, dtype=np.int64),
        )


class ForceStateParams(NamedTuple):
    """The band and the class thresholds (:class:`EvaluationConfig` fields): ``band_min``
    (3,) [N], ``band_sigma``, ``min_ticks`` (``min_state_time`` in ticks), ``period`` [s],
    ``translation_hold`` [s], ``vibration_changes``."""

    band_min: np.ndarray
    band_sigma: float
    min_ticks: int
    period: float
    translation_hold: float
    vibration_changes: int

    @classmethod
    def of(cls, c: EvaluationConfig) -> ForceStateParams:
        return params_of(
            cls,
            c,
            band_min=np.asarray(c.band_min, dtype=np.float64),
            min_ticks=max(1, round(c.min_state_time / c.period)),
            vibration_changes=int(c.vibration_changes),
        )


class ForceStateOut(NamedTuple):
    """One tick's figures per axis (3,): mean force [N], band half-width [N], H, class."""

    mean: np.ndarray
    band: np.ndarray
    changes: np.ndarray
    axis_class: np.ndarray

    @classmethod
    def empty(cls) -> ForceStateOut:
        return cls(np.empty(3), np.empty(3), np.empty(3, np.int64), np.empty(3, np.int64))


@kernel
def force_state_tick(
    window: np.ndarray,
    samples: int,
    f_exp: np.ndarray,
    f_sigma: np.ndarray,
    st: ForceStates,
    p: ForceStateParams,
    out: ForceStateOut,
) -> None:
    """Advance the force states by one tick: ``window`` (w, 3) the last control-rate
    forces along the evaluation's axes [N] (``samples`` of them filled), ``f_exp`` and
    ``f_sigma`` (3,) the expected force and its standard deviation there [N]."""
    n_hist = st.history.shape[0]
    ticks = st.ticks[0]
    k = ticks % n_hist
    n = min(ticks + 1, n_hist)
    for ax in range(3):
        m = 0.0
        for j in range(samples):
            m += window[j, ax]
        m = m / samples if samples > 0 else 0.0
        out.mean[ax] = m
        b = max(p.band_min[ax], p.band_sigma * f_sigma[ax])
        out.band[ax] = b
        err = m - f_exp[ax]
        r = st.raw[ax]
        if err > b:
            r = 1
        elif err < -b:
            r = -1
        elif not ((r == 1 and err > 0.5 * b) or (r == -1 and err < -0.5 * b)):
            r = 0
        st.raw[ax] = r
        st.candidate_ticks[ax] = st.candidate_ticks[ax] + 1 if r == st.candidate[ax] else 1
        st.candidate[ax] = r
        prev = st.state[ax]
        if st.candidate_ticks[ax] >= p.min_ticks:
            st.state[ax] = r
        s = st.state[ax]
        st.history[k, ax] = s
        st.held[ax] = st.held[ax] + p.period if (s != 0 and s == prev) else 0.0
        changes = 0
        plus = False
        minus = False
        first = (ticks + 1 - n) % n_hist
        last_v = st.history[first, ax]
        for j in range(n):
            v = st.history[(first + j) % n_hist, ax]
            if j > 0 and v != last_v:
                changes += 1
            last_v = v
            plus = plus or v == 1
            minus = minus or v == -1
        out.changes[ax] = changes
        if plus and minus and changes >= p.vibration_changes:
            out.axis_class[ax] = VIBRATION
        elif st.held[ax] >= p.translation_hold and not (plus and minus):
            out.axis_class[ax] = TRANSLATION
        else:
            out.axis_class[ax] = NONE
    st.ticks[0] = ticks + 1
