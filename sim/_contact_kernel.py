"""Compiled sinusoid fit of the jack's motion from the plug's wall contacts (numba).

While the plug touches a side wall of the jack, the plug (and so the TCP) sits
at the jack's position plus a fixed gap: the wall's side of the clearance.
Between contacts the plug floats inside the clearance and its deviation says
little about the jack. So every 1 kHz step :func:`fold_step` folds, per lateral
axis, the deviation samples taken in contact with either wall (the contact
force along that axis above the band's force threshold, its sign naming the
wall) into the tick's points, one per sample; once per evaluation tick
:func:`contact_tick` adds them, with exponential forgetting, to the normal
equations of the model

    d(t) = a sin(w t) + b cos(w t) + o_wall

for every angular frequency ``w`` of a fixed grid (the two wall offsets
``o_+``, ``o_-`` are free: the gaps need not be known). The grid frequency with
the smallest residual is the fit's; each frequency's amplitude ``hypot(a, b)``
minus ``k`` standard deviations (from the normal matrix, with a floor on the
residual) bounds the jack's amplitude at that frequency, and the lower bound that
:mod:`sim.evaluation` lets the safety stop act on is the smallest of these over
every grid frequency whose residual is within ``ratio`` of the best's (the
frequency and the amplitude trade off while few contacts are in: a 1.0 mm
vibration at 1.5 Hz, 0.7 periods in, fits best at 1.41 Hz with 1.16 mm). It is
trusted only when both walls have given points, the residual is small, none of
those frequencies is at an edge of the grid and the best amplitude does not
exceed half the deviation's swing over the last period plus the clearance (the
plug is inside the jack, so its swing cannot be much smaller).

Two bands, each with its own grid, force threshold and ``ratio``, are fitted side
by side; the larger trusted bound counts:

- band 0 (``fit_*``, 1.8-6 Hz, 0.3 N, the best frequency alone): at 2-5 Hz a wall's
  contact is mostly an impact of 10-20 ms, 1-8 N, that launches the plug;
- band 1 (``low_fit_*``, 1.3-2.6 Hz, 1 N, within 25 %): at 1.4-2 Hz the plug is
  dragged along by one wall, then the other, too fast to follow the jack but in
  contact for much of the swing. The latch's tab is a spring on the +y side: while
  it is pressed, its 0.3-0.8 N push holds the plug at no fixed gap (the deviation
  moved 0.18 mm in 0.16 s against it, and 1.0 mm at 1.5 Hz fitted as 1.13 mm);
  above 1 N the contacts are the walls'.

Array layout, per band and axis ``ax`` (rows of a lateral axis only are used):

- ``acc`` (NBAND, 3, 2, NB, 3): per wall (0: force < 0, 1: force > 0) and point of
  the tick, its sample count, sum of times [s] and sum of deviations [m];
- ``m`` (NBAND, 3, NW, 4, 4), ``rhs`` (NBAND, 3, NW, 4), ``yy`` (NBAND, 3, NW): the
  forgetting normal equations per grid frequency;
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
#: Frequency bands, each with its own grid, force threshold and fit: 0 the impacts of
#: 2-5 Hz, 1 the drags of 1.4-2 Hz (module docstring).
NBAND = 2


@njit(cache=True, nogil=True)
def fold_step(
    tcp: np.ndarray,
    x_ref: np.ndarray,
    force: np.ndarray,
    t: float,
    ext: np.ndarray,
    acc: np.ndarray,
    lateral: np.ndarray,
    fit_force: np.ndarray,
    rt: np.ndarray,
) -> None:
    """One control-rate sample: the deviation ``tcp - x_ref`` (3,) [m] into the tick's
    extremes ``ext`` (4, 3) (as :func:`sim._swing_kernel.fold_deviation`), and, per band,
    where the contact force (3,) [N] along a lateral axis exceeds the band's
    ``fit_force`` (NBAND,), into that wall's sums ``acc`` at time ``t`` [s]. Positions
    and force are base-frame; ``rt`` (3, 3) turns them into the evaluation's axes."""
    fold_deviation(tcp, x_ref, t, ext, lateral, rt)
    for ax in range(3):
        if not lateral[ax]:
            continue
        f = axis_component(rt, force, ax)
        if abs(f) <= np.min(fit_force):
            continue  # no band's contact
        d = axis_component(rt, tcp, ax) - axis_component(rt, x_ref, ax)
        w = 0 if f < 0.0 else 1
        for band in range(NBAND):
            if abs(f) <= fit_force[band]:
                continue
            b = 0
            while b < NB - 1 and acc[band, ax, w, b, 0] > 0.0:
                b += 1
            acc[band, ax, w, b, 0] += 1.0
            acc[band, ax, w, b, 1] += t
            acc[band, ax, w, b, 2] += d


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
def _band_bound(
    m: np.ndarray,
    rhs: np.ndarray,
    yy: np.ndarray,
    min_points: float,
    rms_max: float,
    sigma_floor: float,
    k_sigma: float,
    ratio: float,
    work: np.ndarray,
    vec: np.ndarray,
    low: np.ndarray,
) -> tuple[int, float, float]:
    """The best grid frequency of one band and axis (normal equations ``m`` (NW, 4, 4),
    ``rhs`` (NW, 4), sums of squares ``yy`` (NW,)), its amplitude [m] and the lower
    bound [m] over every grid frequency whose residual is within ``ratio`` of the best's;
    (-1, 0, 0) when not trusted (too few points either side, residual above ``rms_max``,
    or a frequency the residual cannot rule out at the grid's edge). Scratch: ``work``
    (3, NW) per frequency its residual, amplitude and bound; ``vec`` (3, 4), ``low``
    (4, 4)."""
    nw = m.shape[0]
    th, z, jac = vec[0], vec[1], vec[2]
    jac[2], jac[3] = 0.0, 0.0
    best, best_rms = -1, np.inf
    for j in range(nw):
        work[0, j] = np.inf
        mj = m[j]
        n0, n1 = mj[2, 2], mj[3, 3]
        if n0 < 2.0 or n1 < 2.0 or n0 + n1 < min_points:
            continue
        if not _solve4(mj, rhs[j], th, low):
            continue
        ss = yy[j]
        for r in range(4):
            ss -= th[r] * rhs[j, r]
        amp = math.hypot(th[0], th[1])
        if amp <= 0.0:
            continue
        rms = math.sqrt(max(ss, 0.0) / max(n0 + n1 - 4.0, 0.5))
        jac[0], jac[1] = th[0] / amp, th[1] / amp
        _solve4(mj, jac, z, low)
        var = jac[0] * z[0] + jac[1] * z[1]
        work[0, j], work[1, j] = rms, amp
        work[2, j] = amp - k_sigma * max(rms, sigma_floor) * math.sqrt(max(var, 0.0))
        if rms < best_rms:
            best, best_rms = j, rms
    if best < 0 or best_rms > rms_max:
        return -1, 0.0, 0.0
    # the frequency and the amplitude trade off while few contacts are in: the bound
    # holds for every grid frequency the residual cannot rule out
    bound = np.inf
    for j in range(nw):
        if work[0, j] <= ratio * best_rms:
            if j == 0 or j == nw - 1:
                return -1, 0.0, 0.0
            bound = min(bound, work[2, j])
    return best, work[1, best], bound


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
    ratio: np.ndarray,
    out_amp: np.ndarray,
    out_freq: np.ndarray,
    out_lower: np.ndarray,
) -> None:
    """Advance the fit of every band and lateral axis by one tick of ``tick`` s: the
    tick's extremes into the ring, the walls' points into the normal equations
    (forgetting ``lam`` per band and grid frequency ``omega`` [rad/s]), then each band's
    bound. Writes, per axis, the largest trusted lower bound [m] and that band's
    amplitude [m] and frequency [Hz] (0 when no band is trusted); see the module
    docstring for the gates."""
    p = int(pos[0]) % NR
    pos[0] = p + 1
    work, vec, low = np.empty((3, NW)), np.empty((3, 4)), np.zeros((4, 4))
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
        for band in range(NBAND):
            _add_points(
                acc[band, ax], m[band, ax], rhs[band, ax], yy[band, ax], omega[band], lam[band]
            )
            best, amp, bound = _band_bound(
                m[band, ax],
                rhs[band, ax],
                yy[band, ax],
                min_points,
                rms_max,
                sigma_floor,
                k_sigma,
                ratio[band],
                work,
                vec,
                low,
            )
            if best < 0 or bound <= out_lower[ax]:
                continue
            freq = omega[band, best] / (2.0 * math.pi)
            span = min(NR, max(1, int(round(1.0 / (freq * tick)))))
            hi, lo = -np.inf, np.inf
            for q in range(span):
                e = ring[ax, (p - q) % NR]
                hi = max(hi, e[0])
                lo = min(lo, e[1])
            if not hi > lo or amp > 0.5 * (hi - lo) + clearance:
                continue
            out_amp[ax] = amp
            out_freq[ax] = freq
            out_lower[ax] = max(0.0, bound)


@njit(cache=True, nogil=True)
def _add_points(
    acc: np.ndarray,
    m: np.ndarray,
    rhs: np.ndarray,
    yy: np.ndarray,
    omega: np.ndarray,
    lam: np.ndarray,
) -> None:
    """Forget (``lam`` per grid frequency ``omega``), then add the tick's wall points
    ``acc`` (2, NB, 3) to the normal equations ``m`` (NW, 4, 4), ``rhs`` (NW, 4) and the
    sums of squares ``yy`` (NW,) of one band and axis; empties ``acc``."""
    for j in range(NW):
        lj = lam[j]
        for r in range(4):
            rhs[j, r] *= lj
            for c in range(4):
                m[j, r, c] *= lj
        yy[j] *= lj
    for w in range(2):
        for b in range(NB):
            n = acc[w, b, 0]
            if n <= 0.0:
                break  # the points fill in order
            tm = acc[w, b, 1] / n
            ym = acc[w, b, 2] / n  # a point weighs as many samples as it holds
            acc[w, b, 0] = 0.0
            acc[w, b, 1] = 0.0
            acc[w, b, 2] = 0.0
            o = 2 + w  # the wall's offset: its regressor is 1, the other wall's 0
            for j in range(NW):
                sn = math.sin(omega[j] * tm)
                cs = math.cos(omega[j] * tm)
                mj = m[j]
                mj[0, 0] += n * sn * sn
                mj[0, 1] += n * sn * cs
                mj[1, 0] += n * cs * sn
                mj[1, 1] += n * cs * cs
                mj[0, o] += n * sn
                mj[o, 0] += n * sn
                mj[1, o] += n * cs
                mj[o, 1] += n * cs
                mj[o, o] += n
                rhs[j, 0] += n * sn * ym
                rhs[j, 1] += n * cs * ym
                rhs[j, o] += n * ym
                yy[j] += n * ym * ym


class ContactFit:
    """The fit's arrays for one evaluator, and its once-per-tick call, set up from the
    ``fit_*`` and ``low_fit_*`` fields (and ``clearance``, ``period``) of an
    :class:`~sim.evaluation_config.EvaluationConfig`: per band a geometric grid of NW
    frequencies, forgetting over ``fit_memory`` periods (at least ``fit_memory_min`` s)
    per grid frequency, one point per sample in contact."""

    def __init__(self, config: EvaluationConfig) -> None:
        c = config
        bands = ((c.fit_min_hz, c.fit_max_hz), (c.low_fit_min_hz, c.low_fit_max_hz))
        freqs = np.array([np.geomspace(lo, hi, NW) for lo, hi in bands])
        self.omega = 2.0 * math.pi * freqs
        tau = np.maximum(np.maximum(c.fit_memory / freqs, c.fit_memory_min), c.period)
        self.lam = np.exp(-c.period / tau)
        self.period = c.period
        #: (NBAND,) per band, |F| along a lateral axis [N] above which a sample is a point
        self.forces = np.array([c.fit_force, c.low_fit_force])
        self._ratio = np.array([1.0, c.low_fit_ratio])
        self._gates = (c.fit_points, c.fit_rms, c.fit_sigma, c.fit_k, c.clearance)
        #: (NBAND, 3, 2, NB, 3) this tick's sums of the deviation in contact with a wall
        self.contacts = np.zeros((NBAND, 3, 2, NB, 3))
        self.m = np.zeros((NBAND, 3, NW, 4, 4))
        self.rhs = np.zeros((NBAND, 3, NW, 4))
        self.yy = np.zeros((NBAND, 3, NW))
        self.ring = np.zeros((3, NR, 2))
        self.pos = np.zeros(1, dtype=np.int64)
        self.amplitude = np.zeros(3)
        self.frequency = np.zeros(3)
        self.lower = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Forget every wall sample (the walls' gaps have changed). The arrays are cleared
        in place: the control loop holds ``contacts`` from the start of the run."""
        for a in (self.contacts, self.m, self.rhs, self.yy, self.pos):
            a.fill(0)
        for a in (self.amplitude, self.frequency, self.lower):
            a.fill(0.0)
        self.ring[:, :, 0] = -np.inf
        self.ring[:, :, 1] = np.inf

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
            self._ratio,
            self.amplitude,
            self.frequency,
            self.lower,
        )
        return self.lower
