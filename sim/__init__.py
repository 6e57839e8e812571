"""The simulated RJ45 assembly cell (MuJoCo): arm, wrist F/T, plug and jack, control."""

from sim.cell import Cell as Cell
from sim.cell import CellConfig as CellConfig
from sim.cell import CellState as CellState
from sim.demonstration import Demonstration as Demonstration
from sim.disturbance import Disturbance as Disturbance
from sim.errors import InvalidDemonstration as InvalidDemonstration
from sim.errors import InvalidParameter as InvalidParameter
from sim.errors import RecorderError as RecorderError
from sim.errors import SimError as SimError
from sim.errors import UnsafeReference as UnsafeReference
from sim.impedance import ImpedanceGains as ImpedanceGains
from sim.scene import CellGeometry as CellGeometry
from sim.scripted import InsertionTrace as InsertionTrace
from sim.scripted import straight_insertion as straight_insertion

__all__ = [
    "Cell",
    "CellConfig",
    "CellGeometry",
    "CellState",
    "Demonstration",
    "Disturbance",
    "ImpedanceGains",
    "InsertionTrace",
    "InvalidDemonstration",
    "InvalidParameter",
    "RecorderError",
    "SimError",
    "UnsafeReference",
    "straight_insertion",
]
