"""The simulated RJ45 assembly cell (MuJoCo): arm, wrist F/T, plug and jack, control,
teaching, and admittance execution.

The generalisation helpers (:func:`reference_for_cell`, :class:`GeneraliseConfig`,
:func:`generalise_experiment`) need :mod:`learning`; they load on first use, so that
``import sim`` stays light.
"""

from typing import TYPE_CHECKING, Any

from sim.admittance import Admittance as Admittance
from sim.admittance import AdmittanceConfig as AdmittanceConfig
from sim.cell import Cell as Cell
from sim.cell import CellConfig as CellConfig
from sim.cell import CellState as CellState
from sim.demonstration import Demonstration as Demonstration
from sim.demonstrator import synthesize as synthesize
from sim.demonstrator import synthesize_many as synthesize_many
from sim.disturbance import Disturbance as Disturbance
from sim.errors import InvalidDemonstration as InvalidDemonstration
from sim.errors import InvalidParameter as InvalidParameter
from sim.errors import RecorderError as RecorderError
from sim.errors import SimError as SimError
from sim.errors import UnsafeReference as UnsafeReference
from sim.evaluation_config import EvaluationConfig as EvaluationConfig
from sim.execution import ExecutionConfig as ExecutionConfig
from sim.execution import ExecutionResult as ExecutionResult
from sim.execution import Executor as Executor
from sim.execution import RunSession as RunSession
from sim.feedback import ForceFeedback as ForceFeedback
from sim.feedback import force_feedback as force_feedback
from sim.fixture import FixturePose as FixturePose
from sim.fixture import Frame as Frame
from sim.fixture import random_fixture_poses as random_fixture_poses
from sim.forcefield import DryRun as DryRun
from sim.forcefield import ForceField as ForceField
from sim.haptic import HandleNotHeld as HandleNotHeld
from sim.haptic import HapticConfig as HapticConfig
from sim.haptic import HapticMapping as HapticMapping
from sim.impedance import ImpedanceGains as ImpedanceGains
from sim.recorder import Recorder as Recorder
from sim.recorder import RecorderConfig as RecorderConfig
from sim.reference import Reference as Reference
from sim.scene import CellGeometry as CellGeometry
from sim.scripted import InsertionTrace as InsertionTrace
from sim.scripted import straight_insertion as straight_insertion

if TYPE_CHECKING:
    from sim.generalise import reference_for_cell as reference_for_cell
    from sim.generalise_experiment import GeneraliseConfig as GeneraliseConfig
    from sim.generalise_experiment import generalise_experiment as generalise_experiment

_LAZY = {
    "reference_for_cell": "sim.generalise",
    "GeneraliseConfig": "sim.generalise_experiment",
    "generalise_experiment": "sim.generalise_experiment",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")


__all__ = [
    "Admittance",
    "AdmittanceConfig",
    "Cell",
    "CellConfig",
    "CellGeometry",
    "CellState",
    "Demonstration",
    "Disturbance",
    "DryRun",
    "EvaluationConfig",
    "ExecutionConfig",
    "ExecutionResult",
    "Executor",
    "FixturePose",
    "GeneraliseConfig",
    "ForceFeedback",
    "ForceField",
    "Frame",
    "HandleNotHeld",
    "HapticConfig",
    "HapticMapping",
    "ImpedanceGains",
    "InsertionTrace",
    "InvalidDemonstration",
    "InvalidParameter",
    "Recorder",
    "RecorderConfig",
    "RecorderError",
    "Reference",
    "RunSession",
    "SimError",
    "UnsafeReference",
    "force_feedback",
    "generalise_experiment",
    "random_fixture_poses",
    "reference_for_cell",
    "straight_insertion",
    "synthesize",
    "synthesize_many",
]
