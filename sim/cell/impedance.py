"""Cartesian impedance control of the Panda at torque level.

.. math::

    \\tau = J^T \\left( K e - D \\dot x \\right) + b(q, \\dot q)
          + \\left(I - J^T (J J^T)^{-1} J\\right)\\left(k_n (q_0 - q) - d_n \\dot q\\right)

with the 6-D pose error ``e = [p_target - p, rot_err]`` of the TCP, ``J`` the
6x7 TCP Jacobian, ``b`` MuJoCo's bias forces (gravity, Coriolis) and the
null-space posture term projected with the Moore-Penrose projector so that it
produces no force at the TCP in statics. The arithmetic runs in one compiled
kernel (:mod:`sim.cell._impedance_kernel`); a call costs a few microseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.cell._impedance_kernel import impedance_torque
from sim.errors import InvalidParameter

#: Allowed translational stiffness per axis [N/m] and rotational [N m/rad].
STIFFNESS_RANGE = (0.0, 5000.0)
ROT_STIFFNESS_RANGE = (0.0, 300.0)
DAMPING_RANGE = (0.0, 500.0)


def _vec3(name: str, value: object, lo: float, hi: float) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
        raise InvalidParameter(f"{name} must be finite and within [{lo}, {hi}] per axis, got {arr}")
    return arr


@dataclass(frozen=True, kw_only=True)
class ImpedanceGains:
    """Per-axis gains of the Cartesian impedance (base frame).

    Attributes:
        stiffness: translational stiffness (3,) [N/m].
        damping: translational damping (3,) [N s/m]; None: 2 * ratio * sqrt(K * 2.5 kg).
        damping_ratio: that ratio per axis (3,); None: 1 (a cell uses its task's,
            :class:`~sim.cell.task.ComplianceSpec`).
        rot_stiffness: rotational stiffness (3,) [N m/rad].
        rot_damping: rotational damping (3,) [N m s/rad]; None: 2*sqrt(Kr * 0.05).
        nullspace_stiffness: posture stiffness [N m/rad].
        nullspace_damping: posture damping [N m s/rad].
    """

    stiffness: tuple[float, float, float] = (800.0, 800.0, 800.0)
    damping: tuple[float, float, float] | None = None
    damping_ratio: tuple[float, float, float] | None = None
    rot_stiffness: tuple[float, float, float] = (40.0, 40.0, 40.0)
    rot_damping: tuple[float, float, float] | None = None
    nullspace_stiffness: float = 5.0
    nullspace_damping: float = 1.0

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Validated (6,) stiffness and (6,) damping vectors."""
        k = _vec3("stiffness", self.stiffness, *STIFFNESS_RANGE)
        kr = _vec3("rot_stiffness", self.rot_stiffness, *ROT_STIFFNESS_RANGE)
        if self.damping is None:
            d = 2.0 * np.sqrt(k * 2.5)
            if self.damping_ratio is not None:
                d = d * _vec3("damping_ratio", self.damping_ratio, 0.0, 5.0)
        else:
            d = _vec3("damping", self.damping, *DAMPING_RANGE)
        dr = (
            2.0 * np.sqrt(kr * 0.05)
            if self.rot_damping is None
            else _vec3("rot_damping", self.rot_damping, *DAMPING_RANGE)
        )
        for name, v in (
            ("nullspace_stiffness", self.nullspace_stiffness),
            ("nullspace_damping", self.nullspace_damping),
        ):
            if not (np.isfinite(v) and 0.0 <= v <= 100.0):
                raise InvalidParameter(f"{name} must be within [0, 100], got {v}")
        return np.concatenate([k, kr]), np.concatenate([d, dr])


class ImpedanceController:
    """Torque-level Cartesian impedance for the first 7 dofs of ``model``.

    ``compute`` writes the arm torques into ``data.ctrl[:7]`` (clipped to the
    motors' limits) from the current ``data`` and the target pose.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site: str,
        q_posture: np.ndarray,
        gains: ImpedanceGains | None = None,
    ) -> None:
        self._model = model
        self._site = model.site(site).id
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._tau = np.zeros(7)
        self._zero3 = np.zeros(3)
        self._q0 = np.asarray(q_posture, dtype=np.float64)[:7].copy()
        self._lim = model.actuator_ctrlrange[:7, 1].copy()
        self.set_gains(gains or ImpedanceGains())

    def set_gains(self, gains: ImpedanceGains) -> None:
        """Validate and apply new gains (raises :class:`InvalidParameter`)."""
        k, d = gains.arrays()
        self.gains = gains
        self._k, self._d = k, d
        self._kn, self._dn = gains.nullspace_stiffness, gains.nullspace_damping

    @property
    def stiffness(self) -> np.ndarray:
        """(6,) current stiffness [N/m, N m/rad]."""
        return self._k

    def compute(
        self,
        data: mujoco.MjData,
        p_target: np.ndarray,
        r_target: np.ndarray,
        f_feedforward: np.ndarray | None = None,
    ) -> np.ndarray:
        """Arm torques (7,) [N m] for the target position (3,) [m] and rotation (3, 3).

        ``f_feedforward`` (3,) [N] is an extra force the TCP applies to the
        environment (the admittance loop's desired force), added in task space.
        """
        sid = self._site
        mujoco.mj_jacSite(self._model, data, self._jacp, self._jacr, sid)
        ff = self._zero3 if f_feedforward is None else f_feedforward
        impedance_torque(
            self._jacp,
            self._jacr,
            data.qpos,
            data.qvel,
            data.qfrc_bias,
            data.site_xpos[sid],
            data.site_xmat[sid],
            p_target,
            r_target,
            self._k,
            self._d,
            self._q0,
            self._kn,
            self._dn,
            self._lim,
            ff,
            self._tau,
        )
        tau = self._tau
        return tau
