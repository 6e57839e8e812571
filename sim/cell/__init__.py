"""The cell: the Panda with its wrist F/T sensor and its own Cartesian impedance
controller, the part and its hole on a movable fixture, built with ``MjSpec``.

Imports nothing of the other rooms (``sim.errors`` only).
"""

from sim.cell.core import Cell as Cell
from sim.cell.disturbance import Disturbance as Disturbance
from sim.cell.fixture import FixturePose as FixturePose
from sim.cell.fixture import Frame as Frame
from sim.cell.geometry import CellGeometry as CellGeometry
from sim.cell.impedance import ImpedanceGains as ImpedanceGains
from sim.cell.state import CellConfig as CellConfig
from sim.cell.state import CellState as CellState
from sim.cell.task import Task as Task
from sim.cell.task import load_task as load_task

__all__ = [
    "Cell",
    "CellConfig",
    "CellGeometry",
    "CellState",
    "Disturbance",
    "FixturePose",
    "Frame",
    "ImpedanceGains",
    "Task",
    "load_task",
]
