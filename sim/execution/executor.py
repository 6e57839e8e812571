"""Executing a reference in the cell: admittance (or impedance only), evaluation, safety.

:class:`Executor` holds the cell, the reference and the configuration
(:mod:`sim.execution.config`); each run is a :class:`~sim.execution.session.RunSession`
(phases, evaluation, safe stop), summarised by :mod:`sim.execution.summary`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from sim.cell.task import DEFAULT_TASK
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.evaluation.replay import TraceRecorder
from sim.execution.config import ExecutionConfig, ExecutionResult, Outcome
from sim.execution.session import RunSession

__all__ = [
    "ExecutionConfig",
    "ExecutionResult",
    "Executor",
    "Outcome",
    "RunSession",
    "check_task",
]


def check_task(reference: Reference, cell: Cell) -> None:
    """Refuse a reference taught on another assembly task than the cell holds (a
    reference that names none was taught before tasks: on RJ45)."""
    taught = reference.task or DEFAULT_TASK
    if taught != cell.task.name:
        raise InvalidParameter(
            f"the model was taught on task {taught!r} but the cell holds task "
            f"{cell.task.name!r}: execute it on a {taught!r} cell, or teach {cell.task.name!r}"
        )


class Executor:
    """Runs references in one cell. One run at a time per cell; not thread-safe."""

    def __init__(
        self, cell: Cell, reference: Reference, config: ExecutionConfig | None = None
    ) -> None:
        check_task(reference, cell)
        self.cell = cell
        self.config = config or ExecutionConfig()
        self.dt = cell.config.timestep
        self.ref = reference.resampled(self.dt)

    def start(
        self, disturbance: Disturbance | None = None, *, trace: TraceRecorder | None = None
    ) -> RunSession:
        """Reset the cell and begin a run; advance it with :meth:`RunSession.tick`.
        ``trace`` records the evaluator's inputs (:mod:`sim.evaluation.replay`)."""
        return RunSession(self, disturbance or Disturbance(), trace)

    def run(
        self,
        disturbance: Disturbance | None = None,
        *,
        progress: Callable[[float], None] | None = None,
        stop_event: threading.Event | None = None,
    ) -> ExecutionResult:
        """Execute the reference to the end, as fast as the CPU allows.

        ``progress(fraction)`` is called every 0.1 s of sim time; setting
        ``stop_event`` ends the run early with a safe stop ("stopped by the user").
        """
        session = self.start(disturbance)
        n = 0
        while not session.tick():
            if stop_event is not None and stop_event.is_set():
                session.request_stop("stopped by the user")
            n += 1
            if progress is not None and n % 10 == 0:
                progress(session.progress)
        if progress is not None:
            progress(1.0)
        return session.result()
