"""Compiled sinusoid fit of the jack's motion from the plug's wall contacts (numba).

While the plug touches a side wall of the jack, the plug (and so the TCP) sits
at the jack's position plus a fixed gap: the wall's side of the clearance.
Between contacts the plug floats inside the clearance and its deviation says
little about the jack. So every 1 kHz step :func:`fold_step` folds, per lateral
axis, the deviation samples taken in contact with either wall (the contact
force along that axis above ``fit_force``, its sign naming the wall) into the
tick's points, one per sample; once per evaluation tick :func:`contact_tick`
adds them, with exponential forgetting, to the normal equations of the model

    d(t) = a sin(w t) + b cos(w t) + o_wall

for every angular frequency ``w`` of a fixed grid (the two wall offsets
``o_+``, ``o_-`` are free: the gaps need not be known). The grid frequency with
the smallest residual wins; its amplitude ``hypot(a, b)`` minus ``k`` standard
deviations (from the normal matrix, with a floor on the residual) is a lower
bound of the jack's amplitude that :mod:`sim.evaluation` lets the safety stop
act on. It is trusted only when both walls have given points, the residual is
small, the best frequency is inside the grid (not at an edge) and the amplitude
does not exceed half the deviation's swing over the last period plus the
clearance (the plug is inside the jack, so its swing cannot be much smaller).

Array layout, per axis ``ax`` (rows of a lateral axis only are used):

- ``acc`` (3, 2, NB, 3): per wall (0: force < 0, 1: force > 0) and point of the
  tick, its sample count, sum of times [s] and sum of deviations [m];
- ``m`` (3, NW, 4, 4), ``rhs`` (3, NW, 4), ``yy`` (3, NW): the forgetting normal
  equations per grid frequency;
- ``ring`` (3, NR, 2), ``pos`` (1,): the last NR ticks' deviation max and min [m].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sim._swing_kernel import axis_component, fold_deviation
from sim.evaluation_config import EvaluationConfig

#: Grid frequencies of the fit and ticks of deviation extremes kept for its swing check.
NW = 40
NR = 128
#: Points per wall and tick: one per control-rate sample (a tick longer than NB samples
#: averages the rest into the last point, which weighs as many samples as it holds).
NB = 10


@njit(cache=True, nogil=True)
def fold_step(
    tcp: np.ndarray,
    x_ref: np.ndarray,
    force: np.ndarray,
    t: float,
    ext: np.ndarray,
    acc: np.ndarray,
    lateral: np.ndarray,
    fit_force: float,
    rt: np.ndarray,
) -> None:
    """One control-rate sample: the deviation ``tcp - x_ref`` (3,) [m] into the tick's
    extremes ``ext`` (4, 3) (as :func:`sim._swing_kernel.fold_deviation`), and, where
    the contact force (3,) [N] along a lateral axis exceeds ``fit_force``, into that
    wall's sums ``acc`` at time ``t`` [s]. Positions and force are base-frame; ``rt``
    (3, 3) turns them into the evaluation's axes."""
    fold_deviation(tcp, x_ref, t, ext, lateral, rt)
    for ax in range(3):
        if not lateral[ax]:
            continue
        f = axis_component(rt, force, ax)
        if f < -fit_force or f > fit_force:
            d = axis_component(rt, tcp, ax) - axis_component(rt, x_ref, ax)
            w = 0 if f < 0.0 else 1
            b = 0
            while b < NB - 1 and acc[ax, w, b, 0] > 0.0:
                b += 1
            acc[ax, w, b, 0] += 1.0
            acc[ax, w, b, 1] += t
            acc[ax, w, b, 2] += d


@njit(cache=True, nogil=True)
def _solve4(m: np.ndarray, v: np.ndarray, out: np.ndarray, low: np.ndarray) -> bool:
    """Solve the symmetric 4x4 system ``m out = v`` by Cholesky; False if not positive."""
    for i in range(4):
        for j in range(i + 1):
            s = m[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                if s <= 1e-12 * max(1.0, m[i, i]):
                    return False
                low[i, i] = math.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    for i in range(4):
        s = v[i]
        for k in range(i):
            s -= low[i, k] * out[k]
        out[i] = s / low[i, i]
    for i in range(3, -1, -1):
        s = out[i]
        for k in range(i + 1, 4):
            s -= low[k, i] * out[k]
        out[i] = s / low[i, i]
    return True


@njit(cache=True, nogil=True)
def contact_tick(
    acc: np.ndarray,
    m: np.ndarray,
    rhs: np.ndarray,
    yy: np.ndarray,
    omega: np.ndarray,
    lam: np.ndarray,
    ring: np.ndarray,
    pos: np.ndarray,
    ext: np.ndarray,
    lateral: np.ndarray,
    tick: float,
    min_points: float,
    rms_max: float,
    sigma_floor: float,
    k_sigma: float,
    clearance: float,
    out_amp: np.ndarray,
    out_freq: np.ndarray,
    out_lower: np.ndarray,
) -> None:
    """Advance the fit of every lateral axis by one tick of ``tick`` s: the tick's
    extremes into the ring, the walls' points into the normal equations (forgetting
    ``lam`` per grid frequency ``omega`` [rad/s]), then the best fit. Writes the
    trusted amplitude [m], frequency [Hz] and lower bound [m] per axis (0 when not
    trusted); see the module docstring for the gates."""
    p = int(pos[0]) % NR
    pos[0] = p + 1
    x = np.empty(4)
    th = np.empty(4)
    z = np.empty(4)
    jac = np.zeros(4)
    low = np.zeros((4, 4))
    for ax in range(3):
        out_amp[ax] = 0.0
        out_freq[ax] = 0.0
        out_lower[ax] = 0.0
        if not lateral[ax]:
            continue
        if ext[2, ax] <= ext[0, ax]:
            ring[ax, p, 0] = ext[0, ax]
            ring[ax, p, 1] = ext[2, ax]
        else:
            ring[ax, p, 0] = -np.inf
            ring[ax, p, 1] = np.inf
        for j in range(omega.shape[0]):
            lj = lam[j]
            for r in range(4):
                rhs[ax, j, r] *= lj
                for c in range(4):
                    m[ax, j, r, c] *= lj
            yy[ax, j] *= lj
        for w in range(2):
            for b in range(NB):
                n = acc[ax, w, b, 0]
                if n <= 0.0:
                    break  # the points fill in order
                tm = acc[ax, w, b, 1] / n
                ym = acc[ax, w, b, 2] / n  # a point weighs as many samples as it holds
                acc[ax, w, b, 0] = 0.0
                acc[ax, w, b, 1] = 0.0
                acc[ax, w, b, 2] = 0.0
                for j in range(omega.shape[0]):
                    x[0] = math.sin(omega[j] * tm)
                    x[1] = math.cos(omega[j] * tm)
                    x[2] = 1.0 if w == 0 else 0.0
                    x[3] = 1.0 - x[2]
                    for r in range(4):
                        rhs[ax, j, r] += n * x[r] * ym
                        for c in range(4):
                            m[ax, j, r, c] += n * x[r] * x[c]
                    yy[ax, j] += n * ym * ym
        best, best_rms, best_amp, best_sd = -1, np.inf, 0.0, 0.0
        for j in range(omega.shape[0]):
            mj = m[ax, j]
            n0, n1 = mj[2, 2], mj[3, 3]
            if n0 < 2.0 or n1 < 2.0 or n0 + n1 < min_points:
                continue
            if not _solve4(mj, rhs[ax, j], th, low):
                continue
            ss = yy[ax, j]
            for r in range(4):
                ss -= th[r] * rhs[ax, j, r]
            rms = math.sqrt(max(ss, 0.0) / max(n0 + n1 - 4.0, 0.5))
            if rms < best_rms:
                amp = math.hypot(th[0], th[1])
                if amp <= 0.0:
                    continue
                jac[0], jac[1] = th[0] / amp, th[1] / amp
                _solve4(mj, jac, z, low)
                var = jac[0] * z[0] + jac[1] * z[1]
                sig = max(rms, sigma_floor)
                best, best_rms, best_amp = j, rms, amp
                best_sd = sig * math.sqrt(max(var, 0.0))
        if best <= 0 or best >= omega.shape[0] - 1 or best_rms > rms_max:
            continue
        freq = omega[best] / (2.0 * math.pi)
        span = min(NR, max(1, int(round(1.0 / (freq * tick)))))
        hi, lo = -np.inf, np.inf
        for q in range(span):
            e = ring[ax, (p - q) % NR]
            hi = max(hi, e[0])
            lo = min(lo, e[1])
        if not hi > lo or best_amp > 0.5 * (hi - lo) + clearance:
            continue
        out_amp[ax] = best_amp
        out_freq[ax] = freq
        out_lower[ax] = max(0.0, best_amp - k_sigma * best_sd)


class ContactFit:
    """The fit's arrays for one evaluator, and its once-per-tick call, set up from the
    ``fit_*`` fields (and ``clearance``, ``period``) of an
    :class:`~sim.evaluation_config.EvaluationConfig`: a geometric grid of NW
    frequencies from ``fit_min_hz`` to ``fit_max_hz``, forgetting over ``fit_memory``
    periods (at least ``fit_memory_min`` s) per grid frequency, one point per sample
    in contact."""

    def __init__(self, config: EvaluationConfig) -> None:
        c = config
        freqs = np.geomspace(c.fit_min_hz, c.fit_max_hz, NW)
        self.omega = 2.0 * math.pi * freqs
        tau = np.maximum(np.maximum(c.fit_memory / freqs, c.fit_memory_min), c.period)
        self.lam = np.exp(-c.period / tau)
        self.period = c.period
        self._gates = (c.fit_points, c.fit_rms, c.fit_sigma, c.fit_k, c.clearance)
        self.reset()

    def reset(self) -> None:
        """Forget every wall sample (the walls' gaps have changed)."""
        #: (3, 2, NB, 3) this tick's sums of the deviation in contact with either wall
        self.contacts = np.zeros((3, 2, NB, 3))
        self.m = np.zeros((3, NW, 4, 4))
        self.rhs = np.zeros((3, NW, 4))
        self.yy = np.zeros((3, NW))
        self.ring = np.zeros((3, NR, 2))
        self.ring[:, :, 0] = -np.inf
        self.ring[:, :, 1] = np.inf
        self.pos = np.zeros(1, dtype=np.int64)
        self.amplitude = np.zeros(3)
        self.frequency = np.zeros(3)
        self.lower = np.zeros(3)

    def tick(self, ext: np.ndarray, lateral: np.ndarray) -> np.ndarray:
        """Advance one tick (:func:`contact_tick`) with the tick's extremes ``ext``; returns
        the lower bound (3,) [m] (also kept with the trusted amplitude and frequency as
        attributes)."""
        points, rms, sigma, k, clearance = self._gates
        contact_tick(
            self.contacts,
            self.m,
            self.rhs,
            self.yy,
            self.omega,
            self.lam,
            self.ring,
            self.pos,
            ext,
            lateral,
            self.period,
            points,
            rms,
            sigma,
            k,
            clearance,
            self.amplitude,
            self.frequency,
            self.lower,
        )
        return self.lower
