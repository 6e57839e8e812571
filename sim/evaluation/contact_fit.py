"""The contact fit: the jack's motion from the part's wall contacts, a second lower bound.

The invariant: while the part touches a side wall of the hole it sits at the jack's
position plus that wall's fixed gap (the wall's side of the clearance), whatever it did
between contacts (at 2-5 Hz it floats inside the play near the swing's peaks, and its own
extremes miss the jack's by up to the play). So a sinusoid with one free offset per wall,

    d(t) = a sin(w t) + b cos(w t) + o_wall,

fitted to the deviation samples taken in wall contact (a force along the axis above the
band's ``wall_force``, its sign naming the wall; every control-rate sample a point,
forgetting older ones over ``fit_memory`` periods, at least ``fit_memory_min`` s) over a
grid of frequencies gives the jack's amplitude without knowing the gaps. Each grid
frequency's amplitude less ``fit_k`` standard deviations (from the normal matrix, the
residual floored at ``fit_sigma``) bounds it; while few contacts are in, frequency and
amplitude trade off, so the bound is the smallest over every grid frequency whose
residual is within ``ratio`` of the best's.

It is trusted only when each wall has ``fit_wall_points`` points and both together
``fit_points``, the residual is below ``fit_rms``, none of those frequencies is at an edge
of the grid (a frequency the fit cannot rule out beyond it), and the best amplitude is no
larger than half the deviation's swing over the last period plus the clearance (the part
is inside the hole, so its swing cannot be much smaller than the jack's).

Two bands, each with its own grid, force threshold and ``ratio``, are fitted side by side,
the larger trusted bound counting: ``fit_*`` (1.8-6 Hz, 0.3 N, its best frequency alone),
where a wall's contact is an impact that launches the part, and ``low_fit_*`` (1.3-2.6 Hz,
points above 1 N, ``low_fit_ratio``), where the part is dragged by one wall, then the
other; a latch's spring tab pushes the part with under 1 N at no fixed gap, so its
samples stay out of that band. The latch's click seats the part anew and its tab holds
it: the evaluator stops the fit there.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sim.evaluation._jit import kernel
from sim.evaluation._step_kernel import N_LATERAL
from sim.evaluation.config import EvaluationConfig

__all__ = ["NB", "NBAND", "NR", "NW", "ContactFit", "FitOut", "contact_tick"]

#: Grid frequencies per band, and ticks of deviation extremes kept for the swing check.
NW = 40
NR = 128
#: Points per wall and tick: one per control-rate sample (a tick longer than NB samples
#: averages the rest into the last point, which weighs as many samples as it holds).
NB = 10
#: Frequency bands: 0 the impacts of 2-5 Hz, 1 the drags of 1.4-2 Hz.
NBAND = 2


class FitState(NamedTuple):
    """The fit's sums, per band and axis (lateral rows only are used).

    Attributes:
        walls: (NBAND, 3, 2, NB, 3) the tick's points per wall (0: force < 0, 1: > 0):
            sample count, sum of times [s], sum of deviations [m] (filled at the control
            rate, :func:`sim.evaluation._step_kernel.fold_step`).
        m, rhs, yy: (NBAND, 3, NW, 4, 4), (NBAND, 3, NW, 4), (NBAND, 3, NW): the
            forgetting normal equations and sums of squares per grid frequency.
        ring, pos: (3, NR, 2) the last NR ticks' deviation max and min [m], and (1,) the
            next slot.
    """

    walls: np.ndarray
    m: np.ndarray
    rhs: np.ndarray
    yy: np.ndarray
    ring: np.ndarray
    pos: np.ndarray


class FitGrid(NamedTuple):
    """Per band (NBAND, NW): the grid's angular frequencies [rad/s] and forgetting per
    tick; (NBAND,) the residual ratio within which a frequency cannot be ruled out."""

    omega: np.ndarray
    lam: np.ndarray
    ratio: np.ndarray


class FitParams(NamedTuple):
    """The gates: the tick [s], ``fit_points``, ``fit_wall_points``, ``fit_rms`` [m],
    ``fit_sigma`` [m], ``fit_k``, and the part's clearance per side [m]."""

    tick: float
    min_points: float
    wall_points: float
    rms_max: float
    sigma_floor: float
    k_sigma: float
    clearance: float


class FitOut(NamedTuple):
    """Per axis (3,): the trusted band's amplitude [m] and frequency [Hz], and the largest
    trusted lower bound ``amplitude_floor`` [m] (zeros where no band is trusted)."""

    amplitude: np.ndarray
    frequency: np.ndarray
    amplitude_floor: np.ndarray


@kernel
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


@kernel
def _band_bound(
    m: np.ndarray,
    rhs: np.ndarray,
    yy: np.ndarray,
    p: FitParams,
    ratio: float,
    work: np.ndarray,
    vec: np.ndarray,
    low: np.ndarray,
) -> tuple[int, float, float]:
    """The best grid frequency of one band and axis (normal equations ``m`` (NW, 4, 4),
    ``rhs`` (NW, 4), sums of squares ``yy`` (NW,)), its amplitude [m] and the lower
    bound [m] over every grid frequency whose residual is within ``ratio`` of the best's;
    (-1, 0, 0) when not trusted. Scratch: ``work`` (3, NW) per frequency its residual,
    amplitude and bound; ``vec`` (3, 4), ``low`` (4, 4)."""
    nw = m.shape[0]
    th, z, jac = vec[0], vec[1], vec[2]
    jac[2], jac[3] = 0.0, 0.0
    best, best_rms = -1, np.inf
    for j in range(nw):
        work[0, j] = np.inf
        mj = m[j]
        n0, n1 = mj[2, 2], mj[3, 3]
        if n0 < p.wall_points or n1 < p.wall_points or n0 + n1 < p.min_points:
            continue
        if not _solve4(mj, rhs[j], th, low):
            continue
        ss = yy[j]
        for r in range(4):
            ss -= th[r] * rhs[j, r]
        amp = math.hypot(th[0], th[1])
        if amp <= 0.0:
            continue
        # four parameters: the sinusoid's two and the walls' offsets
        rms = math.sqrt(max(ss, 0.0) / max(n0 + n1 - 4.0, 0.5))
        jac[0], jac[1] = th[0] / amp, th[1] / amp
        _solve4(mj, jac, z, low)
        var = jac[0] * z[0] + jac[1] * z[1]
        work[0, j], work[1, j] = rms, amp
        work[2, j] = amp - p.k_sigma * max(rms, p.sigma_floor) * math.sqrt(max(var, 0.0))
        if rms < best_rms:
            best, best_rms = j, rms
    if best < 0 or best_rms > p.rms_max:
        return -1, 0.0, 0.0
    bound = np.inf
    for j in range(nw):
        if work[0, j] <= ratio * best_rms:
            if j == 0 or j == nw - 1:
                return -1, 0.0, 0.0
            bound = min(bound, work[2, j])
    return best, work[1, best], bound


@kernel
def contact_tick(st: FitState, grid: FitGrid, p: FitParams, ext: np.ndarray, out: FitOut) -> None:
    """Advance the fit of every band and lateral axis by one tick: the tick's deviation
    extremes ``ext`` (4, 3) into the ring, the walls' points into the normal equations,
    then each band's bound into ``out`` (module docstring for the gates)."""
    p_slot = int(st.pos[0]) % NR
    st.pos[0] = p_slot + 1
    nw = grid.omega.shape[1]
    work, vec, low = np.empty((3, nw)), np.empty((3, 4)), np.zeros((4, 4))
    for ax in range(3):
        out.amplitude[ax] = 0.0
        out.frequency[ax] = 0.0
        out.amplitude_floor[ax] = 0.0
    for ax in range(N_LATERAL):
        if ext[2, ax] <= ext[0, ax]:
            st.ring[ax, p_slot, 0] = ext[0, ax]
            st.ring[ax, p_slot, 1] = ext[2, ax]
        else:
            st.ring[ax, p_slot, 0] = -np.inf
            st.ring[ax, p_slot, 1] = np.inf
        for band in range(grid.omega.shape[0]):
            m, rhs, yy = st.m[band, ax], st.rhs[band, ax], st.yy[band, ax]
            _add_points(st.walls[band, ax], m, rhs, yy, grid.omega[band], grid.lam[band])
            best, amp, bound = _band_bound(m, rhs, yy, p, grid.ratio[band], work, vec, low)
            if best < 0 or bound <= out.amplitude_floor[ax]:
                continue
            freq = grid.omega[band, best] / (2.0 * math.pi)
            span = min(NR, max(1, int(round(1.0 / (freq * p.tick)))))
            hi, lo = -np.inf, np.inf
            for q in range(span):
                e = st.ring[ax, (p_slot - q) % NR]
                hi = max(hi, e[0])
                lo = min(lo, e[1])
            if not hi > lo or amp > 0.5 * (hi - lo) + p.clearance:
                continue
            out.amplitude[ax] = amp
            out.frequency[ax] = freq
            out.amplitude_floor[ax] = max(0.0, bound)


@kernel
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
    for j in range(omega.shape[0]):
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
            for j in range(omega.shape[0]):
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
    """The fit's arrays for one evaluator and its once-per-tick call, set up from the
    ``fit_*`` and ``low_fit_*`` fields (and ``clearance``, ``period``) of a resolved
    :class:`~sim.evaluation.config.EvaluationConfig`: per band a geometric grid of NW
    frequencies, forgetting over ``fit_memory`` periods (at least ``fit_memory_min`` s)."""

    def __init__(self, config: EvaluationConfig) -> None:
        c = config
        assert c.clearance is not None, "resolve the evaluation against the cell first"
        bands = ((c.fit_min_hz, c.fit_max_hz), (c.low_fit_min_hz, c.low_fit_max_hz))
        freqs = np.array([np.geomspace(lo, hi, NW) for lo, hi in bands])
        tau = np.maximum(np.maximum(c.fit_memory / freqs, c.fit_memory_min), c.period)
        self.grid = FitGrid(
            omega=2.0 * math.pi * freqs,
            lam=np.exp(-c.period / tau),
            ratio=np.array([1.0, c.low_fit_ratio]),
        )
        self.params = FitParams(
            tick=float(c.period),
            min_points=float(c.fit_points),
            wall_points=float(c.fit_wall_points),
            rms_max=float(c.fit_rms),
            sigma_floor=float(c.fit_sigma),
            k_sigma=float(c.fit_k),
            clearance=float(c.clearance),
        )
        #: (NBAND,) per band, |F| along a lateral axis [N] above which a sample is a point
        self.wall_force = np.array([c.fit_force, c.low_fit_force])
        self.state = FitState(
            walls=np.zeros((NBAND, 3, 2, NB, 3)),
            m=np.zeros((NBAND, 3, NW, 4, 4)),
            rhs=np.zeros((NBAND, 3, NW, 4)),
            yy=np.zeros((NBAND, 3, NW)),
            ring=np.zeros((3, NR, 2)),
            pos=np.zeros(1, dtype=np.int64),
        )
        self.out = FitOut(np.zeros(3), np.zeros(3), np.zeros(3))
        self.reset()

    def reset(self) -> None:
        """Forget every wall sample (the walls' gaps have changed). The arrays are cleared
        in place: the control loop holds ``state.walls`` from the start of the run."""
        for a in (*self.state[:4], self.state.pos, *self.out):
            a.fill(0)
        self.state.ring[:, :, 0] = -np.inf
        self.state.ring[:, :, 1] = np.inf

    def tick(self, ext: np.ndarray) -> np.ndarray:
        """Advance one tick with the tick's extremes ``ext``; returns the lower bound (3,)
        [m] (``out`` keeps it with the trusted amplitude and frequency)."""
        contact_tick(self.state, self.grid, self.params, ext, self.out)
        return self.out.amplitude_floor
