"""Execution: a run of a reference in the cell (admittance or impedance only), judged by
the evaluation, stopped safely, recorded and summarised; the force-field dry run before it.

Imports the cell, control and evaluation rooms.
"""

from sim.execution.config import ExecutionConfig as ExecutionConfig
from sim.execution.config import ExecutionResult as ExecutionResult
from sim.execution.executor import Executor as Executor
from sim.execution.forcefield import DryRun as DryRun
from sim.execution.forcefield import ForceField as ForceField
from sim.execution.session import RunSession as RunSession

__all__ = ["DryRun", "ExecutionConfig", "ExecutionResult", "Executor", "ForceField", "RunSession"]
