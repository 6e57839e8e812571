"""The simulated assembly cell (MuJoCo), in rooms that import one way:

``cell`` <- ``control`` <- {``teaching``, ``evaluation``} <- ``execution`` <- ``experiments``

- :mod:`sim.cell`: the arm with its wrist F/T and impedance controller, part and hole,
  fixture, disturbances;
- :mod:`sim.control`: the admittance law and the reference it follows;
- :mod:`sim.teaching`: haptic mapping, feedback, recorder, scripted demonstrator;
- :mod:`sim.evaluation`: the force-state evaluation and the safety stop's bounds;
- :mod:`sim.execution`: a run (follow, judge, stop, record), and the dry run;
- :mod:`sim.experiments`: Table 1, generalisation, sweeps.

This module re-exports the names the other packages use.

The generalisation helpers (:func:`reference_for_cell`, :class:`GeneraliseConfig`,
:func:`generalise_experiment`) need :mod:`learning`; they load on first use, so that
``import sim`` stays light.
"""

from typing import TYPE_CHECKING, Any

from sim.cell.core import Cell as Cell
from sim.cell.core import CellConfig as CellConfig
from sim.cell.core import CellState as CellState
from sim.cell.disturbance import Disturbance as Disturbance
from sim.cell.fixture import FixturePose as FixturePose
from sim.cell.fixture import Frame as Frame
from sim.cell.fixture import random_fixture_poses as random_fixture_poses
from sim.cell.impedance import ImpedanceGains as ImpedanceGains
from sim.cell.scene import CellGeometry as CellGeometry
from sim.cell.scripted import InsertionTrace as InsertionTrace
from sim.cell.scripted import straight_insertion as straight_insertion
from sim.cell.task import BUILTIN as BUILTIN_TASKS
from sim.cell.task import Task as Task
from sim.cell.task import load_task as load_task
from sim.control.admittance import Admittance as Admittance
from sim.control.admittance import AdmittanceConfig as AdmittanceConfig
from sim.control.reference import Reference as Reference
from sim.errors import InvalidDemonstration as InvalidDemonstration
from sim.errors import InvalidParameter as InvalidParameter
from sim.errors import RecorderError as RecorderError
from sim.errors import SimError as SimError
from sim.errors import UnsafeReference as UnsafeReference
from sim.evaluation.config import EvaluationConfig as EvaluationConfig
from sim.execution.executor import ExecutionConfig as ExecutionConfig
from sim.execution.executor import ExecutionResult as ExecutionResult
from sim.execution.executor import Executor as Executor
from sim.execution.executor import RunSession as RunSession
from sim.execution.forcefield import DryRun as DryRun
from sim.execution.forcefield import ForceField as ForceField
from sim.teaching.demonstration import Demonstration as Demonstration
from sim.teaching.demonstrator import synthesize as synthesize
from sim.teaching.demonstrator import synthesize_many as synthesize_many
from sim.teaching.feedback import ForceFeedback as ForceFeedback
from sim.teaching.feedback import force_feedback as force_feedback
from sim.teaching.haptic import HandleNotHeld as HandleNotHeld
from sim.teaching.haptic import HapticConfig as HapticConfig
from sim.teaching.haptic import HapticMapping as HapticMapping
from sim.teaching.recorder import Recorder as Recorder
from sim.teaching.recorder import RecorderConfig as RecorderConfig

if TYPE_CHECKING:
    from sim.experiments.generalise import reference_for_cell as reference_for_cell
    from sim.experiments.generalise_experiment import GeneraliseConfig as GeneraliseConfig
    from sim.experiments.generalise_experiment import generalise_experiment as generalise_experiment

_LAZY = {
    "reference_for_cell": "sim.experiments.generalise",
    "GeneraliseConfig": "sim.experiments.generalise_experiment",
    "generalise_experiment": "sim.experiments.generalise_experiment",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")


__all__ = [
    "BUILTIN_TASKS",
    "Task",
    "load_task",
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
