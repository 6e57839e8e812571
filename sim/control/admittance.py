"""Admittance control around the inner impedance loop (the paper's eqs. (3) and (4)).

Conventions: every force here is the force the environment exerts on the plug
(what the wrist sensor reports), base frame [N]; positions are the TCP in the
base frame [m]. Per axis ``i`` and control step ``k`` (period ``dt`` [s]):

.. math::

    F^{d}_k = F^{exp}_k + R_c K_{adm} (x_k - x^{ref}_k)
    \\qquad \\text{(eq. 3; with the robot's sign: } -F^d = K_{adm}(x^{ref} - x) - F^{exp})

    e_k = F_k - F^{d}_k

    K \\delta_k + D \\frac{\\delta_k - \\delta_{k-1}}{dt} = e_k
    \\;\\Rightarrow\\;
    \\delta_k = \\frac{(D/dt)\\,\\delta_{k-1} + e_k}{K + D/dt}
    \\qquad \\text{(eq. 4, backward Euler)}

    x^{cmd}_k = x^{ref}_k + \\delta_k, \\qquad
    f^{ff}_k = -\\operatorname{sign}(F^{exp}_k)\\,
        \\min\\left(|F^{exp}_k|,\\; \\max(\\operatorname{sign}(F^{exp}_k) F_k, 0) + m\\right)

The commanded position ``x_cmd`` and the feedforward force ``f_ff`` (the
force the robot adds at the TCP) go to the inner Cartesian impedance loop.
The feedforward realises the expected force, but never pushes harder than
the environment currently resists plus a margin ``m`` (``ff_margin``): when
a resistance gives way (the latch's click) the push gives way with it
instead of lunging the plug into the floor.
Eq. (4) of the paper, ``F_d = F + K (dX - dX_old) + D dXdot``, is the same
balance written for one step: the offset's stiffness and damping terms take up
the force error. For a constant error ``e`` from rest the offset is

.. math:: \\delta_k = \\frac{e}{K}\\left(1 - a^k\\right),\\quad a = \\frac{D/dt}{K + D/dt}

Units: K [N/m], D [N s/m], K_adm [N/m], R_c [-], delta [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.control._admittance_kernel import admittance_step
from sim.errors import InvalidParameter

#: The paper's admittance damping (x, y, z) [N s/m]: light across (the offset follows a
#: moving fixture up to ~10 Hz), heavy along the insertion.
PAPER_DAMPING = (5.0, 5.0, 200.0)


def _axes(
    name: str, value: tuple[float, float, float], lo: float, hi: float, *, open_low: bool = False
) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    bad_low = np.any(arr <= lo) if open_low else np.any(arr < lo)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or bad_low or np.any(arr > hi):
        bound = "(" if open_low else "["
        raise InvalidParameter(
            f"{name} must be 3 finite values in {bound}{lo:g}, {hi:g}], got {value}"
        )
    return arr


@dataclass(frozen=True, kw_only=True)
class AdmittanceConfig:
    """Admittance parameters, per axis (x, y, z) of the base frame.

    Attributes:
        stiffness: K of eq. (4) [N/m]: how much offset a force error buys.
        damping: D of eq. (4) [N s/m]. Heavy along the insertion axis z so that the
            offset does not lunge the plug forward when the latch gives way (the click).
            None: :data:`PAPER_DAMPING` until the part is in the hole, then the task's
            lateral damping (:class:`~sim.cell.task.ComplianceSpec`,
            :meth:`Admittance.set_lateral_damping`).
        k_adm: K_adm of eq. (3) [N/m]: weight of the position error in the desired force.
        rc: admittance weight R_c (the paper's experiment uses 1).
        max_offset: bound on |delta| per axis [m] (the inner loop never strays further).
        rc_translation: R_c used along an axis classified as translation.
        rc_vibration: R_c used along an axis classified as vibration.
        rc_time_constant: first-order smoothing of R_c changes [s] (no bumps).
        ff_margin: how much more than the measured resistance the feedforward may push [N].
    """

    stiffness: tuple[float, float, float] = (300.0, 300.0, 600.0)
    damping: tuple[float, float, float] | None = None
    k_adm: tuple[float, float, float] = (100.0, 100.0, 100.0)
    rc: float = 1.0
    max_offset: float = 0.004
    rc_translation: float = 0.3
    rc_vibration: float = 0.5
    rc_time_constant: float = 0.2
    ff_margin: float = 0.3

    def __post_init__(self) -> None:
        _axes("stiffness", self.stiffness, 0.0, 1e5, open_low=True)
        if self.damping is not None:
            _axes("damping", self.damping, 0.0, 1e4)
        _axes("k_adm", self.k_adm, 0.0, 1e5)
        for name in ("rc", "rc_translation", "rc_vibration"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 10.0):
                raise InvalidParameter(f"{name} must be within [0, 10], got {v}")
        if not (math.isfinite(self.max_offset) and 0.0 < self.max_offset <= 0.02):
            raise InvalidParameter(f"max_offset must be in (0, 0.02] m, got {self.max_offset}")
        if not (math.isfinite(self.ff_margin) and 0.0 <= self.ff_margin <= 100.0):
            raise InvalidParameter(f"ff_margin must be within [0, 100] N, got {self.ff_margin}")
        if not (math.isfinite(self.rc_time_constant) and 0.0 <= self.rc_time_constant <= 5.0):
            raise InvalidParameter(
                f"rc_time_constant must be within [0, 5] s, got {self.rc_time_constant}"
            )


class Admittance:
    """The discrete admittance law of the module docstring, one step at a time.

    ``step`` runs compiled (:mod:`sim.control._admittance_kernel`, about a microsecond);
    the executor calls it at the control rate.
    """

    def __init__(self, config: AdmittanceConfig, dt: float) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"dt must be a positive number of seconds, got {dt}")
        self.config = config
        self.dt = dt
        self._k = np.asarray(config.stiffness, dtype=np.float64)
        self._d_dt = np.zeros(3)
        self._den = np.zeros(3)
        self._damp(PAPER_DAMPING if config.damping is None else config.damping)
        self._kadm = np.asarray(config.k_adm, dtype=np.float64)
        self.offset = np.zeros(3)
        self.rc = np.full(3, config.rc)
        self._rc_goal = self.rc.copy()

    def _damp(self, damping: tuple[float, float, float]) -> None:
        self._d_dt[:] = np.asarray(damping, dtype=np.float64) / self.dt
        self._den[:] = self._k + self._d_dt

    def set_lateral_damping(self, damping: float) -> None:
        """Eq. (4)'s D along x and y [N s/m] from now on (the offset carries over)."""
        self._d_dt[:2] = damping / self.dt
        self._den[:2] = self._k[:2] + self._d_dt[:2]

    def reset(self) -> None:
        """Back to rest: no offset, the configured R_c and damping."""
        self._damp(PAPER_DAMPING if self.config.damping is None else self.config.damping)
        self.offset[:] = 0.0
        self.rc[:] = self.config.rc
        self._rc_goal[:] = self.config.rc

    def set_rc_goal(self, rc: np.ndarray) -> None:
        """New target weights (3,); ``rc`` moves there with the configured time constant."""
        self._rc_goal[:] = rc

    def relax_rc(self, elapsed: float) -> None:
        """Advance the first-order R_c smoothing by ``elapsed`` seconds."""
        tau = self.config.rc_time_constant
        alpha = 1.0 if tau <= 0 else 1.0 - math.exp(-elapsed / tau)
        self.rc += alpha * (self._rc_goal - self.rc)

    def step(
        self,
        force: np.ndarray,
        position: np.ndarray,
        x_ref: np.ndarray,
        f_exp: np.ndarray,
        out_cmd: np.ndarray,
        out_ff: np.ndarray,
    ) -> None:
        """One control step: update ``offset``, write ``x_ref + offset`` into ``out_cmd``
        and the feedforward force into ``out_ff``.

        Args:
            force: (3,) measured force on the plug [N].
            position: (3,) current TCP position [m].
            x_ref: (3,) reference position at this step [m].
            f_exp: (3,) expected force at this step [N].
            out_cmd: (3,) commanded position, written in place [m].
            out_ff: (3,) feedforward force the robot applies, written in place [N].
        """
        cfg = self.config
        admittance_step(
            force,
            position,
            x_ref,
            f_exp,
            self.offset,
            self.rc,
            self._kadm,
            self._d_dt,
            self._den,
            cfg.max_offset,
            cfg.ff_margin,
            out_cmd,
            out_ff,
        )
