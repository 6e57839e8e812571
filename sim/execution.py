"""Executing a reference in the cell: admittance (or impedance only), evaluation, safety.

:class:`Executor` holds the cell, the reference and the configuration
(:mod:`sim.execution_config`); each run is a :class:`~sim.run_session.RunSession`
(phases, evaluation, safe stop), summarised by :mod:`sim.run_summary`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from sim.cell import Cell
from sim.disturbance import Disturbance
from sim.execution_config import ExecutionConfig, ExecutionResult, Outcome
from sim.reference import Reference
from sim.run_session import RunSession

__all__ = ["ExecutionConfig", "ExecutionResult", "Executor", "Outcome", "RunSession"]


class Executor:
    """Runs references in one cell. One run at a time per cell; not thread-safe."""

    def __init__(
        self, cell: Cell, reference: Reference, config: ExecutionConfig | None = None
    ) -> None:
        self.cell = cell
        self.config = config or ExecutionConfig()
        self.dt = cell.config.timestep
        self.ref = reference.resampled(self.dt)

    def start(self, disturbance: Disturbance | None = None) -> RunSession:
        """Reset the cell and begin a run; advance it with :meth:`RunSession.tick`."""
        return RunSession(self, disturbance or Disturbance())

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
