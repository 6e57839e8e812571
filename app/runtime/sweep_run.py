"""What a sweep backend is given (:class:`SweepRun`) and hands back (:class:`CaseDone`)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from app.runtime.worker_tasks import SweepModel
from app.runtime.workers import WorkerPool
from sim.experiments.sweep import Case

__all__ = ["ATTEMPTS", "SWEEP_PRIORITY", "CaseDone", "SweepRun"]

#: Times a case is tried when its worker dies.
ATTEMPTS = 2
#: Priority of sweep cases in a shared pool (after interactive work at 0).
SWEEP_PRIORITY = 1
OnRow = Callable[["CaseDone"], None]


@dataclass(frozen=True, kw_only=True)
class CaseDone:
    """A finished case: its row, the seconds its simulation took, how often it was tried."""

    row: dict[str, Any]
    compute_s: float
    attempts: int = 1


@dataclass(kw_only=True)
class SweepRun:
    """What a backend needs: the model, the cases, the listeners.

    Attributes:
        model: the learned model as the workers get it
            (:func:`app.runtime.worker_tasks.sweep_model`).
        cases: the cases to run (any subset of a design).
        on_row: called for each finished case (in the calling thread).
        should_stop: polled; True drops what has not finished.
        workers: processes (process) or actors (ray); None: one per core.
        pool: a running pool to use (process); None starts one for this run.
        ray_address: a cluster to join (ray); None starts a local one.
        nice: the scheduling niceness of the processes the run starts (its own pool's
            workers, a local Ray's actors; a joined cluster keeps its own); None: this
            process's. The server gives its pool's, so the live cell keeps its core.
    """

    model: SweepModel
    cases: Sequence[Case]
    on_row: OnRow | None = None
    should_stop: Callable[[], bool] | None = None
    workers: int | None = None
    pool: WorkerPool | None = None
    ray_address: str | None = None
    nice: int | None = None

    def nice_offset(self) -> int:
        """How far below this process the processes the run starts are niced (``nice``
        as an increment; a process can only lower its own priority)."""
        return 0 if self.nice is None else max(0, self.nice - os.nice(0))

    def stopped(self) -> bool:
        return self.should_stop is not None and self.should_stop()

    def emit(self, done: CaseDone, rows: list[dict[str, Any]]) -> None:
        rows.append(done.row)
        if self.on_row is not None:
            self.on_row(done)
