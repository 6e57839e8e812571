"""Where a sweep's cases run: ``serial`` (this thread), ``process`` (a worker pool,
the default) or ``ray`` (a Ray cluster: :mod:`app.runtime.sweep_ray`).

Every backend runs :func:`sim.experiments.sweep.run_case` on the same cases with the same
reference, so one design gives the same rows, row for row, on each (a case's
result depends on the case alone, never on the worker or the order). Rows are
handed to ``on_row`` as they finish (any order) and returned sorted by case
index. A worker that dies mid-case costs that case one retry; a second death
records it as ``error`` with the reason, and the sweep goes on. ``should_stop``
is polled about every 0.1 s: queued cases are dropped, running ones asked to
stop, and the finished ones kept.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, CancelledError
from concurrent.futures import wait as wait_futures
from typing import Any

from app.runtime.sweep_run import ATTEMPTS, SWEEP_PRIORITY, CaseDone, SweepRun
from app.runtime.workers import WorkerDied, WorkerPool
from sim.errors import InvalidParameter
from sim.experiments.sweep import Case, CaseCancelled, error_row

__all__ = ["BACKENDS", "run_cases"]

BACKENDS = ("serial", "process", "ray")
#: How long a stop waits for running cases to acknowledge [s] (to keep a case that
#: finished meanwhile); a case that has not stopped by then is dropped.
_STOP_GRACE_S = 0.5
#: How long closing a sweep's own pool waits for its workers to exit before killing them [s].
_CLOSE_S = 0.5


def run_cases(backend: str, run: SweepRun) -> list[dict[str, Any]]:
    """Run ``run.cases`` on ``backend``; the rows of the finished cases, by case index."""
    if backend not in BACKENDS:
        raise InvalidParameter(f"unknown backend {backend!r}; allowed: {list(BACKENDS)}")
    if backend == "serial":
        rows = _serial(run)
    elif backend == "process":
        rows = _process(run)
    else:
        from app.runtime.sweep_ray import run_ray

        rows = run_ray(run)
    return sorted(rows, key=lambda r: r["index"])


def _serial(run: SweepRun) -> list[dict[str, Any]]:
    from app.runtime import worker_tasks
    from sim.experiments.sweep import run_case

    cell = worker_tasks.cell(run.model.task)
    ref = worker_tasks.reference_at(run.model)
    rows: list[dict[str, Any]] = []
    for case in run.cases:
        if run.stopped():
            break
        t0 = time.perf_counter()
        try:
            row = run_case(cell, ref, case, should_stop=run.stopped)
        except CaseCancelled:
            break
        except Exception as exc:  # noqa: BLE001 - the case is recorded as an error
            row = error_row(case, f"{type(exc).__name__}: {exc}")
        run.emit(CaseDone(row=row, compute_s=time.perf_counter() - t0), rows)
    return rows


def _process(run: SweepRun) -> list[dict[str, Any]]:
    own = run.pool is None
    pool = run.pool or WorkerPool(
        run.workers, nice=run.nice_offset(), warm="app.runtime.worker_tasks:warm"
    )
    rows: list[dict[str, Any]] = []
    pending: dict[Any, tuple[Case, int, Any]] = {}

    shared = {"model": (run.model.key, run.model)}  # crosses to each worker once

    def submit(case: Case, attempt: int) -> None:
        payload = {"case": case.as_dict()}
        # A retry goes ahead of the queued cases, so that a case's attempts run together.
        priority = SWEEP_PRIORITY if attempt == 1 else SWEEP_PRIORITY - 1
        handle = pool.submit(
            "app.runtime.worker_tasks:sweep_case", payload, priority=priority, shared=shared
        )
        pending[handle.future] = (case, attempt, handle)

    try:
        for case in run.cases:
            submit(case, 1)
        while pending:
            if run.stopped():
                _stop_all(run, pending, rows)
                break
            done, _ = wait_futures(list(pending), timeout=0.1, return_when=FIRST_COMPLETED)
            for fut in done:
                case, attempt, _ = pending.pop(fut)
                _collect(run, fut, case, attempt, rows, submit)
    finally:
        if own:
            pool.close(timeout=_CLOSE_S)
    return rows


def _collect(
    run: SweepRun,
    fut: Any,
    case: Case,
    attempt: int,
    rows: list[dict[str, Any]],
    retry: Callable[[Case, int], None],
) -> None:
    """Record a finished future: its row, a retry after a worker's death, or an error row."""
    try:
        row, compute_s = fut.result()
    except (CancelledError, CaseCancelled):
        return
    except WorkerDied as exc:
        if attempt < ATTEMPTS and not run.stopped():
            retry(case, attempt + 1)
            return
        reason = f"the worker died {attempt} times running this case ({exc})"
        run.emit(CaseDone(row=error_row(case, reason), compute_s=0.0, attempts=attempt), rows)
        return
    except Exception as exc:  # noqa: BLE001 - the case is recorded as an error
        row = error_row(case, f"{type(exc).__name__}: {exc}")
        compute_s = 0.0
    run.emit(CaseDone(row=row, compute_s=compute_s, attempts=attempt), rows)


def _stop_all(
    run: SweepRun, pending: dict[Any, tuple[Case, int, Any]], rows: list[dict[str, Any]]
) -> None:
    """Drop the queued cases, ask the running ones to stop, wait briefly for them, and keep
    those that finished meanwhile."""
    for _, _, handle in pending.values():
        handle.abort()
    done, _ = wait_futures(list(pending), timeout=_STOP_GRACE_S)
    for fut in done:
        case, attempt, _ = pending[fut]
        _collect(run, fut, case, attempt, rows, lambda _case, _attempt: None)
    pending.clear()
