"""The Franka as an :class:`~sim.execution.robot_loop.Arm`, through franky.

Frames: franky reports ``O_T_EE`` (the end effector in the base frame) and ``F_T_EE``
(the end effector in the flange frame); the skill's tool offset is the TCP in the
flange frame (``F_T_TCP``), so ``O_T_TCP = O_T_EE @ inv(F_T_EE) @ F_T_TCP`` and a TCP
target ``T`` becomes the end-effector target ``T @ inv(F_T_TCP) @ F_T_EE``. franky's
quaternions are xyzw; ours are wxyz.

The force: ``O_F_ext_hat_K[:3]``, libfranka's estimate of the external force acting on
the robot at its stiffness frame, in the base frame: the environment's force on the part,
the studio's convention (:data:`WRENCH_SIGN` is the one place that says so).

Gains and pacing: the damping is the studio's cell's (:class:`sim.cell.ImpedanceGains`:
``2 sqrt(K m)`` with the arm's apparent mass at the TCP, ``m`` = 2.5 kg), not franky's default
``2 sqrt(K)`` (critical for 1 kg: about 0.6 of critical for the FR3, which overshoots a
stopping target by a tenth of its lag). The target carries the reference's velocity as
franky's twist feedforward, so the damping acts on the error from a moving target and the
arm does not trail it by ``v D / K``. :meth:`FrankyArm.tick` paces by the robot's clock
(``RobotState.time``, one count per real-time cycle): a cycle ends when the robot's clock
has advanced a period, so the reference never runs ahead of the arm when the robot (a
simulation on a loaded host) runs slower than the wall clock.

Connecting: libfranka waits long for a host that does not answer, so :func:`connect`
first opens the robot's command port (TCP 1337) with a timeout of a few seconds and
raises :class:`RobotUnavailable` with one line when nothing answers.
"""

from __future__ import annotations

import socket

import numpy as np

from sim.cell import ImpedanceGains
from sim.control.reference import quat_to_matrices
from sim.errors import SimError
from sim.execution.robot_loop import ArmReading

__all__ = [
    "WRENCH_SIGN",
    "FrankyArm",
    "RobotUnavailable",
    "connect",
    "damping",
    "pose_matrix",
]

#: The studio's force (the environment's on the part) is this times ``O_F_ext_hat_K``.
WRENCH_SIGN = 1.0
#: libfranka's command port.
COMMAND_PORT = 1337
#: Seconds to wait for the robot's command port.
CONNECT_TIMEOUT = 3.0
#: A stiffness change smaller than this fraction is not sent (franky smooths gains anyway).
_GAIN_STEP = 0.02


class RobotUnavailable(SimError):
    """No robot answers, or the connection to it was lost."""


def pose_matrix(position: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """(4, 4) homogeneous transform of a position (3,) [m] and a rotation wxyz (4,)."""
    t = np.eye(4)
    t[:3, :3] = quat_to_matrices(np.asarray(quat_wxyz, dtype=np.float64)[None, :])[0]
    t[:3, 3] = position
    return t


def damping(stiffness: np.ndarray) -> np.ndarray:
    """(6,) Cartesian damping [N s/m, N m s/rad] for a (6,) stiffness: the cell's rule."""
    k = np.asarray(stiffness, dtype=np.float64)
    return ImpedanceGains(stiffness=tuple(k[:3]), rot_stiffness=tuple(k[3:])).arrays()[1]


def connect(host: str):  # -> franky.Robot
    """A franky robot at ``host`` (real-time kernel not required), or RobotUnavailable
    within :data:`CONNECT_TIMEOUT` s when nothing answers there."""
    try:
        with socket.create_connection((host, COMMAND_PORT), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as exc:
        raise RobotUnavailable(
            f"no robot answers at {host}:{COMMAND_PORT} ({exc.strerror or exc}); check the "
            "address, that the arm is powered and FCI is enabled in Desk"
        ) from None
    import franky

    try:
        robot = franky.Robot(host, realtime_config=franky.RealtimeConfig.Ignore)
    except Exception as exc:  # franky raises its own (NetworkException, IncompatibleVersion)
        raise RobotUnavailable(f"the robot at {host} refused the connection: {exc}") from None
    robot.recover_from_errors()
    return robot


class FrankyArm:
    """TCP pose, force and impedance targets of a franky robot; ``tracker`` is a franky
    ``CartesianImpedanceTracker`` already in control."""

    def __init__(self, robot, tool: np.ndarray, tracker=None) -> None:
        """``tool``: (4, 4) ``F_T_TCP``, the skill's tool offset."""
        self.robot, self.tracker = robot, tracker
        f_t_ee = np.array(robot.state.F_T_EE.matrix)
        self.ee_t_tcp = np.linalg.inv(f_t_ee) @ tool
        self.tcp_t_ee = np.linalg.inv(self.ee_t_tcp)
        self._k = np.zeros(6)
        self._clock: int | None = None  # the robot's time at the last tick [ms]
        self.period_ms = 1

    def tcp(self, o_t_ee: np.ndarray) -> np.ndarray:
        """(4, 4) ``O_T_TCP`` of an end-effector pose."""
        return o_t_ee @ self.ee_t_tcp

    def ee_target(self, position: np.ndarray, rotation: np.ndarray):  # -> franky.Affine
        import franky

        t = np.eye(4)
        t[:3, :3], t[:3, 3] = rotation, position
        return franky.Affine(t @ self.tcp_t_ee)

    def read(self) -> ArmReading:
        s = self.robot.state
        t = self.tcp(np.array(s.O_T_EE.matrix))
        return ArmReading(
            q=np.asarray(s.q, dtype=np.float64),
            position=t[:3, 3].copy(),
            rotation=t[:3, :3].copy(),
            force=WRENCH_SIGN * np.asarray(s.O_F_ext_hat_K, dtype=np.float64)[:3],
        )

    def command(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        stiffness: np.ndarray,
        velocity: np.ndarray | None = None,
        acceleration: np.ndarray | None = None,
    ) -> None:
        import franky

        assert self.tracker is not None, "command needs a tracker in control"
        if np.any(np.abs(stiffness - self._k) > _GAIN_STEP * np.maximum(self._k, 1.0)):
            self._k = np.array(stiffness, dtype=np.float64)
            gains = franky.CartesianImpedanceGains.diagonal(self._k, damping(self._k))
            self.tracker.set_gains(gains=gains)
        twist = accel = None
        if velocity is not None:  # the TCP's and the end effector's linear velocity agree
            twist = franky.Twist(np.asarray(velocity, dtype=np.float64), np.zeros(3))
        if acceleration is not None:
            a = np.asarray(acceleration, dtype=np.float64)
            accel = franky.TwistAcceleration(a, np.zeros(3))
        self.tracker.set_target(self.ee_target(position, rotation), twist, accel)

    def tick(self) -> float | None:
        """Wait until the robot's clock advanced :attr:`period_ms`; its seconds since the
        last tick (the robot's, not the wall's), or None once control is lost."""
        assert self.tracker is not None
        while True:
            if self.tracker.tick() is None:
                return None
            now = int(self.tracker.state.time.to_msec())
            last = self._clock
            if last is None or now - last >= self.period_ms:
                self._clock = now
                return self.period_ms * 1e-3 if last is None else (now - last) * 1e-3
