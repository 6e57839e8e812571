"""What runs inside a worker process (:mod:`app.services.workers`): ``fn(payload, ctx)``.

Each worker builds one cell (:func:`warm`) and keeps it, and keeps the last
few references it resampled (keyed by the caller), so that a sweep's cases
cost their simulation and little else. Payloads carry plain arrays and the
sim package's frozen configs; results go back as plain values (rows, arrays,
:class:`~sim.execution.ExecutionResult`). Nothing here touches the store.

The same functions run in the caller's thread when there is no pool
(``call(..., TaskContext(...))``), so both paths compute the same thing.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from types import SimpleNamespace
from typing import Any

from app.services.worker_main import TaskContext

__all__ = ["headless_run", "learn", "sweep_case", "vibration", "warm"]

#: Resampled references a worker keeps, by key.
_KEEP_REFERENCES = 4
#: A headless run reports progress and new events at most this often [s].
_PROGRESS_PERIOD_S = 0.25

_local = threading.local()
_refs: OrderedDict[str, Any] = OrderedDict()
_refs_lock = threading.Lock()


def cell() -> Any:
    """This thread's cell, built once (a worker process runs its tasks in one thread; a
    caller without a pool runs them in its own threads, each with its own cell)."""
    found = getattr(_local, "cell", None)
    if found is None:
        from sim import Cell

        found = _local.cell = Cell()
    return found


def warm(_payload: Any = None, _ctx: TaskContext | None = None) -> None:
    """Build the cell (a worker's initializer)."""
    cell()


def reference(key: str | None, arrays: dict[str, Any]) -> Any:
    """The reference of model ``arrays`` (t, position, position_cov, force, force_cov)
    at the cell's control period, resampled once per ``key``."""
    from sim.reference import Reference

    with _refs_lock:
        if key is not None and key in _refs:
            _refs.move_to_end(key)
            return _refs[key]
    ref = Reference.from_model(SimpleNamespace(**arrays), cell().config.timestep)
    if key is not None:
        with _refs_lock:
            _refs[key] = ref
            while len(_refs) > _KEEP_REFERENCES:
                _refs.popitem(last=False)
    return ref


def sweep_case(payload: dict[str, Any], ctx: TaskContext) -> tuple[dict[str, Any], float]:
    """One sweep case: ``{"key", "model": arrays, "case": Case.as_dict()}`` -> (row,
    seconds it computed)."""
    from sim.fixture import FixturePose
    from sim.sweep import Case, run_case

    ref = reference(payload["key"], payload["model"])
    c = cell()
    if not c.fixture_pose.is_default:  # a headless run before it may have moved the jack
        c.set_fixture_pose(FixturePose())
    t0 = time.perf_counter()
    row = run_case(c, ref, Case.from_dict(payload["case"]), should_stop=ctx.stopped)
    return row, time.perf_counter() - t0


def posed(pose: Any = None) -> Any:
    """This thread's cell, reset, its jack at ``pose`` (a FixturePose; None: the default).
    A worker's cell keeps its pose between tasks, so every task that needs one says it."""
    from sim.fixture import FixturePose

    c = cell()
    pose = pose or FixturePose()
    if c.fixture_pose != pose:
        c.set_fixture_pose(pose)
    else:
        c.reset()
    return c


def learn(payload: dict[str, Any], ctx: TaskContext) -> dict[str, Any]:
    """Learn from ``{"demos": [Demonstration], "config": LearnConfig, "frames": each
    demonstration's frames or None}``, then the dry run at the default jack pose;
    progress ``{"stage", "fraction"}``. Returns ``{"arrays", "metadata", "dry_run"}``."""
    from learning import learn as learn_model
    from sim.forcefield import ForceField
    from sim.generalise import reference_for_cell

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
    c = posed(None)
    verdict = ForceField(c, reference_for_cell(model, c)).dry_run().summary()
    return {"arrays": model.to_arrays(), "metadata": model.metadata(), "dry_run": verdict}


def headless_run(payload: dict[str, Any], ctx: TaskContext) -> Any:
    """Execute ``{"learned": LearnedModel, "pose": FixturePose, "config", "disturbance"}``
    with the jack at ``pose`` (a task-parameterised model is moved there) as fast as the
    CPU allows; progress ``{"progress", "phase", "events": new events}``; a stop request
    ends it with a safe stop. Returns the :class:`~sim.execution.ExecutionResult`."""
    from sim.execution import Executor
    from sim.generalise import reference_for_cell

    c = posed(payload.get("pose"))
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
    "amplitude", "trials"}`` at the default jack pose (a task-parameterised model is moved
    there); progress: the fraction done. Returns ``{"rows", "amplitude_m", "spread",
    "traces"}``."""
    from sim.experiments import vibration_experiment
    from sim.generalise import reference_for_cell

    result = vibration_experiment(
        reference_for_cell(payload["learned"], posed(None)),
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


def model_arrays(model: Any) -> dict[str, Any]:
    """The five arrays a reference needs, from a learned model (or anything with them)."""
    out = {k: getattr(model, k) for k in ("t", "position", "position_cov", "force")}
    out["force_cov"] = getattr(model, "force_cov", None)
    if out["force_cov"] is None:
        import numpy as np

        out["force_cov"] = np.zeros((out["t"].shape[0], 3, 3))
    return out
