"""The experiment service: the paper's Table 1 (insertions under fixture vibration).

Each experiment is a row of kind ``experiment`` in the runs table: ``queued``
-> ``running`` (with progress) -> ``succeeded`` with the table rows as its
outcome and every insertion's traces (named ``f<freq>_<controller>.<trace>``),
or ``failed``; a crash leaves it ``interrupted``. The insertions run headless
in a worker process (:mod:`app.runtime.worker_tasks`), never in the live
cell; this process writes what they give back.
"""

from __future__ import annotations

import time
from typing import Any

from app.runtime.workers import run_task
from app.schemas import VibrationIn
from app.services.core import Core
from app.services.jobs import Job
from app.services.models import load_model
from app.services.runs import run_out
from app.services.tasks import check_model_task, session_task

__all__ = ["start_vibration"]


def _vibration(st: Core, job: Job, run_id: int, model: Any, body: VibrationIn, task: Any) -> Any:
    """The insertions in a worker process; progress and the result are written here."""
    runs = st.store.runs
    last = [0.0]

    def progress(fraction: float) -> None:
        job.report(fraction, "inserting")
        if time.monotonic() - last[0] > 0.25 and fraction < 1.0:
            last[0] = time.monotonic()
            st.writer.submit(runs.update_progress, run_id, fraction)

    try:
        runs.mark_running(run_id)
        payload = {
            "learned": model,
            "freqs": tuple(body.freqs_hz),
            "amplitude": body.amplitude_mm * 1e-3,
            "trials": body.trials,
            "task": task,
        }
        result = run_task(
            st.jobs.workers,
            "app.runtime.worker_tasks:vibration",
            payload,
            on_progress=progress,
            stop=job.stop_event,
        )
        outcome = {
            "rows": result["rows"],
            "amplitude_m": result["amplitude_m"],
            "spread": result["spread"],
            "trials": body.trials,
        }
        st.writer.call(
            lambda: runs.finish(run_id, "succeeded", outcome=outcome, traces=result["traces"])
        )
        return {"run_id": run_id, "rows": result["rows"]}
    except BaseException as exc:
        if runs.get(run_id)["active"]:
            runs.finish(run_id, "failed", outcome={"error": f"{type(exc).__name__}: {exc}"})
        raise


def start_vibration(st: Core, body: VibrationIn) -> dict[str, Any]:
    """Queue the vibration experiment of ``body.model_id`` (one at a time: 429 ``busy``);
    returns the experiment as the API shows a run."""
    info, model = load_model(st, body.model_id)
    session_id = info["session_id"] if body.session is None else st.session_id(body.session)
    task = session_task(st, session_id)
    check_model_task(model, task, f"session {session_id}")
    params = {**body.model_dump(), "task": task.name}
    with st.control:
        st.jobs.check_room("experiment")  # 429 busy: one experiment at a time
        run_id = st.store.runs.create(
            session_id, kind="experiment", model_id=body.model_id, params=params
        )
        st.jobs.submit(
            "experiment",
            lambda job: _vibration(st, job, run_id, model, body, task),
            ref={"run_id": run_id, "experiment": "vibration"},
        )
    return run_out(st, st.store.runs.get(run_id))
