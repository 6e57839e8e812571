"""The cell's parameters and its immutable snapshot (plain values, base frame, SI units)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.cell.fixture import FixturePose
from sim.cell.impedance import ImpedanceGains
from sim.cell.scene import CellGeometry
from sim.cell.task import Task, load_task
from sim.errors import InvalidParameter


@dataclass(frozen=True, kw_only=True)
class CellConfig:
    """Parameters of the cell.

    Attributes:
        task: the assembly task (:mod:`sim.cell.task`; default RJ45).
        geometry: plug, jack and fixture dimensions; None (the default) takes the
            task's (a geometry given here overrides them, the task's success and plan
            stay).
        timestep: physics step and control period [s] (1 ms = 1 kHz control).
        gains: impedance gains used at reset.
        home_height: TCP height above the jack's mouth at reset [m].
        ft_cutoff_hz: the wrist sensor's first-order low-pass cutoff [Hz] (a real
            F/T sensor's anti-aliasing filter; it removes the contact solver's
            millisecond chatter before anyone samples the force), None for raw.
        fixture_pose: the jack's pose when the cell is built (then
            :meth:`Cell.set_fixture_pose`).
    """

    task: Task = field(default_factory=lambda: load_task(None))
    geometry: CellGeometry | None = None
    timestep: float = 0.001
    gains: ImpedanceGains = field(default_factory=ImpedanceGains)
    home_height: float = 0.06
    ft_cutoff_hz: float | None = 50.0
    fixture_pose: FixturePose = field(default_factory=FixturePose)

    def __post_init__(self) -> None:
        if not isinstance(self.task, Task):
            raise InvalidParameter(f"task must be a sim.Task, got {type(self.task).__name__}")
        if self.geometry is None:
            object.__setattr__(self, "geometry", self.task.geometry)
        if not 1e-4 <= self.timestep <= 0.002:
            raise InvalidParameter(f"timestep must be within [0.1, 2] ms, got {self.timestep}")
        if not 0.0 <= self.home_height <= 0.3:
            raise InvalidParameter(f"home_height must be within [0, 0.3] m, got {self.home_height}")
        if self.ft_cutoff_hz is not None and not 1.0 <= self.ft_cutoff_hz <= 1000.0:
            raise InvalidParameter(
                f"ft_cutoff_hz must be within [1, 1000] Hz or None, got {self.ft_cutoff_hz}"
            )


@dataclass(frozen=True, kw_only=True)
class CellState:
    """Immutable snapshot of the cell (base frame, SI units).

    Attributes:
        time: simulation time [s].
        q: (7,) arm joint positions [rad].
        tcp_position: (3,) plug tip position [m].
        tcp_quat: (4,) plug orientation, wxyz.
        tcp_velocity: (6,) linear [m/s] and angular [rad/s] velocity.
        target: (3,) commanded TCP position [m].
        force: (3,) force the environment exerts on the plug, weight compensated [N].
        torque: (3,) torque the environment exerts on the plug about the sensor site [N m].
        fixture_offset: fixture slide position along the jack's y axis [m] (0 at its pose).
        depth: insertion depth along the jack's axis (0 at the mouth, positive inside;
            0 outside the jack) [m].
        latch_angle: latch tab angle [rad] (rest angle outward, 0 pressed flush).
        latch: the tab has snapped out behind the lip.
        success: full depth (within 1 mm) with the latch engaged.
    """

    time: float
    q: np.ndarray
    tcp_position: np.ndarray
    tcp_quat: np.ndarray
    tcp_velocity: np.ndarray
    target: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    fixture_offset: float
    depth: float
    latch_angle: float
    latch: bool
    success: bool

    def as_dict(self) -> dict[str, object]:
        out: dict[str, object] = {}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out
