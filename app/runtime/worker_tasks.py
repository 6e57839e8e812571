"""What runs inside a worker process (:mod:`app.runtime.workers`): ``fn(payload, ctx)``.

Each worker builds one cell (:func:`warm`) and keeps it, and keeps the last
few sweep models it was sent and their references per jack pose (by the
model's digest), so that a sweep's cases cost their simulation and little
else. Payloads carry plain arrays and the sim package's frozen configs;
results go back as plain values (rows, arrays,
:class:`~sim.execution.executor.ExecutionResult`). Nothing here touches the store.

The same functions run in the caller's thread when there is no pool
(``call(..., TaskContext(...))``), so both paths compute the same thing.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from app.runtime.worker_main import TaskContext

__all__ = [
    "SweepModel",
    "headless_run",
    "learn",
    "reference_at",
    "sweep_case",
    "sweep_model",
    "vibration",
    "warm",
]

#: Resampled references a worker keeps (by model and jack pose), and learned models.
_KEEP_REFERENCES = 16  # a few MB each (about 30 floats per control step)
_KEEP_MODELS = 4
#: A headless run reports progress and new events at most this often [s].
_PROGRESS_PERIOD_S = 0.25

_local = threading.local()
_refs: OrderedDict[tuple[str, Any], Any] = OrderedDict()
_models: OrderedDict[str, Any] = OrderedDict()
_kept_lock = threading.Lock()


#: Cells a thread keeps, one per assembly task (the last few used).
_KEEP_CELLS = 2


def cell(task: Any = None) -> Any:
    """This thread's cell of assembly task ``task`` (a :class:`sim.Task`; None: the
    default, RJ45), built once (a worker process runs its tasks in one thread; a caller
    without a pool runs them in its own threads, each with its own cells)."""
    from sim import load_task

    task = load_task(task)
    cells: OrderedDict[Any, Any] | None = getattr(_local, "cells", None)
    if cells is None:
        cells = _local.cells = OrderedDict()
    found = cells.get(task)
    if found is None:
        from sim import Cell, CellConfig

        found = cells[task] = Cell(CellConfig(task=task))
        while len(cells) > _KEEP_CELLS:
            cells.popitem(last=False)
    cells.move_to_end(task)
    return found


def warm(_payload: Any = None, _ctx: TaskContext | None = None) -> None:
    """Build the default cell (a worker's initializer)."""
    cell()


@dataclass(frozen=True, kw_only=True)
class SweepModel:
    """A learned model as a sweep ships it to its workers (plain values; build it with
    :func:`sweep_model`).

    Attributes:
        key: a digest of the arrays and metadata (workers keep the model by it).
        arrays: :meth:`LearnedModel.to_arrays`; metadata: :meth:`LearnedModel.metadata`.
        task: the :class:`sim.Task` whose cell the cases run in (None: RJ45).
    """

    key: str
    arrays: dict[str, Any]
    metadata: dict[str, Any]
    task: Any = None


def sweep_model(model: Any, task: Any = None) -> SweepModel:
    """The :class:`SweepModel` of a :class:`~learning.LearnedModel`, run in ``task``'s cell."""
    import hashlib
    import json

    import numpy as np

    arrays, metadata = model.to_arrays(), model.metadata()
    h = hashlib.sha1(usedforsecurity=False)
    h.update(json.dumps(metadata, sort_keys=True, default=str).encode())
    for name in sorted(arrays):
        arr = np.ascontiguousarray(arrays[name])
        h.update(name.encode() + str(arr.shape).encode() + arr.dtype.str.encode() + arr.tobytes())
    if task is not None:
        h.update(json.dumps(task.as_dict(), sort_keys=True, default=str).encode())
    return SweepModel(key=h.hexdigest()[:16], arrays=arrays, metadata=metadata, task=task)


def _kept(kept: OrderedDict[Any, Any], key: Any, keep: int, make: Callable[[], Any]) -> Any:
    """``kept[key]``, made by ``make()`` (outside the lock) the first time; ``kept`` holds
    the ``keep`` most recently used."""
    with _kept_lock:
        if key in kept:
            kept.move_to_end(key)
            return kept[key]
    value = make()
    with _kept_lock:
        kept[key] = value
        while len(kept) > keep:
            kept.popitem(last=False)
    return value


def _learned(model: SweepModel) -> Any:
    """The learned model of ``model``, rebuilt once per key."""
    from learning import LearnedModel

    return _kept(
        _models,
        model.key,
        _KEEP_MODELS,
        lambda: LearnedModel.from_arrays(model.arrays, model.metadata),
    )


def reference_at(model: SweepModel) -> Callable[[Any], Any]:
    """``at(cell) -> Reference``: ``model`` at the cell's jack pose
    (:func:`sim.experiments.generalise.reference_for_cell`: a task-parameterised model moves with
    the jack, a plain one stays as taught), computed once per model and pose and kept."""
    from sim.experiments.generalise import reference_for_cell

    key, learned = model.key, _learned(model)

    def at(c: Any) -> Any:
        pose = c.fixture_pose
        # A plain model's reference does not depend on the jack: one for every pose.
        ref_key = (key, (pose.x, pose.y, pose.yaw) if learned.frame_names else None)
        return _kept(_refs, ref_key, _KEEP_REFERENCES, lambda: reference_for_cell(learned, c))

    return at


def sweep_case(payload: dict[str, Any], ctx: TaskContext) -> tuple[dict[str, Any], float]:
    """One sweep case: ``{"model": SweepModel, "case": Case.as_dict()}`` -> (row,
    seconds it computed). The jack goes where the case says
    (:func:`sim.experiments.sweep.run_case`).
    A pool sends the model to each worker once (a shared payload field)."""
    from sim.experiments.sweep import Case, run_case

    at = reference_at(payload["model"])
    t0 = time.perf_counter()
    c = cell(payload["model"].task)
    row = run_case(c, at, Case.from_dict(payload["case"]), should_stop=ctx.stopped)
    return row, time.perf_counter() - t0


def posed(pose: Any = None, task: Any = None) -> Any:
    """This thread's cell of ``task`` (None: RJ45), reset, its jack at ``pose`` (a
    FixturePose; None: the default). A worker's cell keeps its pose between tasks, so
    every task that needs one says it."""
    from sim.cell.fixture import FixturePose

    c = cell(task)
    pose = pose or FixturePose()
    if c.fixture_pose != pose:
        c.set_fixture_pose(pose)
    else:
        c.reset()
    return c


def learn(payload: dict[str, Any], ctx: TaskContext) -> dict[str, Any]:
    """Learn from ``{"demos": [Demonstration], "config": LearnConfig, "frames": each
    demonstration's frames or None, "task": the session's Task}``, then the dry run at
    the default jack pose in that task's cell;
    progress ``{"stage", "fraction"}``. Returns ``{"arrays", "metadata", "dry_run"}``."""
    from learning import learn as learn_model
    from sim.execution.forcefield import ForceField
    from sim.experiments.generalise import reference_for_cell

    def progress(stage: str, fraction: float) -> None:
        if ctx.stopped():
            raise InterruptedError("learning was stopped (the studio is shutting down)")
        ctx.progress({"stage": stage, "fraction": fraction})

    model = learn_model(
        payload["demos"],
        config=payload["config"],
        progress=progress,
        frames=payload.get("frames"),
    )
    ctx.progress({"stage": "dry_run", "fraction": 0.0})
    c = posed(None, payload.get("task"))
    verdict = ForceField(c, reference_for_cell(model, c)).dry_run().summary()
    return {"arrays": model.to_arrays(), "metadata": model.metadata(), "dry_run": verdict}


def headless_run(payload: dict[str, Any], ctx: TaskContext) -> Any:
    """Execute ``{"learned": LearnedModel, "pose": FixturePose, "config", "disturbance",
    "task": Task}`` in the task's cell with the jack at ``pose`` (a task-parameterised
    model is moved there) as fast as the CPU allows; progress ``{"progress", "phase",
    "events": new events}``; a stop request ends it with a safe stop. Returns the
    :class:`~sim.execution.executor.ExecutionResult`."""
    from sim.execution.executor import Executor
    from sim.experiments.generalise import reference_for_cell

    c = posed(payload.get("pose"), payload.get("task"))
    ref = reference_for_cell(payload["learned"], c)
    session = Executor(c, ref, payload["config"]).start(payload["disturbance"])
    sent, last = 0, time.monotonic()
    while not session.tick():
        if ctx.stopped():
            session.request_stop("stopped by the user")
        if time.monotonic() - last >= _PROGRESS_PERIOD_S:
            last = time.monotonic()
            events = session.rec.events
            ctx.progress(
                {"progress": session.progress, "phase": session.phase, "events": events[sent:]}
            )
            sent = len(events)
    result = session.result()
    return result


def vibration(payload: dict[str, Any], ctx: TaskContext) -> dict[str, Any]:
    """The vibration experiment (Table 1) of ``{"learned": LearnedModel, "freqs",
    "amplitude", "trials", "task"}`` at the default jack pose (a task-parameterised
    model is moved there); progress: the fraction done. Returns ``{"rows", "amplitude_m", "spread",
    "traces"}``."""
    from sim.experiments.generalise import reference_for_cell
    from sim.experiments.vibration import vibration_experiment

    result = vibration_experiment(
        reference_for_cell(payload["learned"], posed(None, payload.get("task"))),
        freqs=tuple(payload["freqs"]),
        amplitude=payload["amplitude"],
        trials=int(payload.get("trials", 1)),
        progress=ctx.progress,
        workers=1,
    )
    traces = {}
    for (freq, ctrl), res in result["results"].items():  # type: ignore[union-attr]
        for name, arr in res.record.traces.items():
            traces[f"f{freq:g}_{ctrl}.{name}"] = arr
    return {
        "rows": result["rows"],
        "amplitude_m": result["amplitude_m"],
        "spread": result["spread"],
        "traces": traces,
    }
