"""A sweep's cases on cells of one assembly task, in threads, and the jack poses it visits.

:func:`run_task_cases` runs :func:`sim.experiments.sweep.run_case` for each case,
each thread in its own cell of the task (MuJoCo and the compiled kernels release the
GIL, so threads run in parallel). A case's row depends on the case alone (placing the
jack and the executor's start reset the cell), so any number of threads gives the
same rows. :func:`design_poses` lists the distinct jack poses of a design's cases, at
which a sweep's dry run checks the reference.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from sim.cell.core import Cell
from sim.cell.fixture import FixturePose
from sim.cell.state import CellConfig
from sim.cell.task import Task
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.experiments.sweep import Case, error_row, run_case

__all__ = ["design_poses", "run_task_cases"]

OnRow = Callable[[dict[str, Any]], None]


def design_poses(cases: Sequence[Case]) -> list[FixturePose]:
    """The distinct jack poses of ``cases`` (:meth:`Case.fixture_pose`), in first-seen
    order; the default pose for a design without jack axes."""
    seen: dict[tuple[float, float, float], FixturePose] = {}
    for case in cases:
        pose = case.fixture_pose()
        seen.setdefault((pose.x, pose.y, pose.yaw), pose)
    return list(seen.values()) or [FixturePose()]


def run_task_cases(
    task: Task,
    reference_at: Callable[[Cell], Reference],
    cases: Sequence[Case],
    *,
    workers: int = 1,
    on_row: OnRow | None = None,
) -> list[dict[str, Any]]:
    """Run ``cases`` in cells of ``task`` on ``workers`` threads; the rows by case index.

    ``reference_at(cell)`` gives the reference at the cell's jack pose (called from the
    worker threads). A case that raises is recorded as an ``error`` row with the reason;
    ``on_row(row)`` is called for each finished row (under a lock, any order).
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 64:
        raise InvalidParameter(f"workers must be a whole number within [1, 64], got {workers!r}")
    rows: list[dict[str, Any]] = []
    lock = threading.Lock()
    n = max(1, min(workers, len(cases)))

    def work(mine: Sequence[Case]) -> None:
        cell = Cell(CellConfig(task=task))
        for case in mine:
            try:
                row = run_case(cell, reference_at, case)
            except Exception as exc:  # noqa: BLE001 - the case is recorded as an error
                row = error_row(case, f"{type(exc).__name__}: {exc}")
            with lock:
                rows.append(row)
                if on_row is not None:
                    on_row(row)

    with ThreadPoolExecutor(max_workers=n) as pool:
        for fut in [pool.submit(work, list(cases[w::n])) for w in range(n)]:
            fut.result()
    return sorted(rows, key=lambda r: r["index"])
