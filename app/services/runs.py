"""The run service: execute a model with admittance control under a disturbance, in the background.

One run at a time. A real-time run (the default) executes in the live cell:
the simulation thread ticks its :class:`~sim.execution.executor.RunSession` at wall
clock pace, so it is visible in the 3-D view, and reports events, progress
and the final record through :class:`RunService` (a
:class:`~app.live.RunListener`) to the store writer. A headless run
(``realtime: false``) executes as fast as the CPU allows in a worker
process's own cell (:mod:`app.runtime.worker_tasks`), whose events and
progress come back to this process. Either way the run row is
``queued``/``running`` until it ends; a crash leaves it ``interrupted`` at the
next start.
"""

from __future__ import annotations

import threading
from concurrent.futures import CancelledError
from typing import Any

import numpy as np

from app.errors import Conflict
from app.runtime.workers import run_task
from app.schemas import RunIn
from app.services.core import Core
from app.services.jobs import Job, wait_until
from app.services.models import dry_run_summary, load_model
from app.services.tasks import check_model_task, session_task
from sim.cell.disturbance import Disturbance
from sim.cell.fixture import FixturePose
from sim.errors import UnsafeReference
from sim.evaluation.config import EvaluationConfig
from sim.execution.executor import ExecutionConfig, ExecutionResult
from sim.execution.record import RunRecord
from sim.experiments.generalise import reference_for_cell

_STATUS = {"success": "succeeded", "failed": "failed", "stopped": "stopped"}


def _event_rows(events: list[dict[str, Any]]) -> list[tuple[float, str, str, dict[str, Any]]]:
    rows = []
    for e in events:
        extra = {k: v for k, v in e.items() if k not in ("t", "kind", "reason")}
        rows.append(
            (float(e.get("t", 0.0)), str(e.get("kind", "event")), str(e.get("reason", "")), extra)
        )
    return rows


class RunService:
    """Starts, stops and records runs; the live run's listener (callbacks never block)."""

    def __init__(self, studio: Core) -> None:
        self._st = studio
        self._lock = threading.Lock()
        self._active: int | None = None

    @property
    def active(self) -> int | None:
        return self._active

    # -- starting ------------------------------------------------------------------

    def start(self, body: RunIn) -> dict[str, Any]:
        st = self._st
        info, model = load_model(st, body.model_id)
        d = body.disturbance
        disturbance = Disturbance(
            kind=d.kind,
            amplitude=d.amplitude_mm * 1e-3,
            frequency=d.frequency_hz,
            shift=d.shift_mm * 1e-3,
        )
        evaluation = EvaluationConfig.with_limits(
            force_limit_n=body.force_limit_n,
            amplitude_limit_mm=body.amplitude_limit_mm,
            amplitude_band_mm=body.amplitude_band_mm,
        )
        config = ExecutionConfig(use_admittance=body.admittance, evaluation=evaluation)
        session_id = info["session_id"] if body.session is None else st.session_id(body.session)
        task = session_task(st, session_id)
        check_model_task(model, task, f"session {session_id}")
        if body.realtime and st.sim.cell.task.name != task.name:
            raise Conflict(
                f"the live cell holds task {st.sim.cell.task.name!r}, session {session_id} task "
                f"{task.name!r}; POST /api/sessions/{session_id}/activate first, or run it "
                "headless (realtime: false)"
            )
        pose = st.sim.cell.fixture_pose
        verdict = self._verdict(body.model_id, info, model, pose, task)
        if not verdict.get("safe", False) and not body.force:
            raise UnsafeReference(
                f"the dry run refuses model {body.model_id}: "
                f"{'; '.join(verdict.get('reasons', [])) or 'unsafe'}; pass force: true to "
                "execute it anyway"
            )
        reference = reference_for_cell(model, st.sim.cell)
        params = {
            **body.model_dump(),
            "dry_run": verdict,
            "fixture_pose": pose.as_mm_deg(),
            "task": task.name,
        }
        with st.control:
            if st.sim.cell.fixture_pose != pose or (
                body.realtime and st.sim.cell.task.name != task.name
            ):
                raise Conflict("the jack moved while the run was being prepared; start it again")
            if self._active is not None:
                raise Conflict(
                    f"run {self._active} is active; one run executes at a time "
                    f"(POST /api/runs/{self._active}/stop to end it)"
                )
            if body.realtime:
                st.sim.check_idle("executing a run")
            else:
                st.jobs.check_room("run")  # 429 busy when the lane is full
            run_id = st.store.runs.create(
                session_id, kind="run", model_id=body.model_id, params=params
            )
            self._active = run_id
            try:
                if body.realtime:
                    st.sim.start_run(
                        run_id,
                        reference,
                        config,
                        disturbance,
                        self,
                        keep_disturbance=body.keep_disturbance,
                    )
                    st.writer.submit(st.store.runs.mark_running, run_id)
                else:
                    st.jobs.submit(
                        "run",
                        lambda job: self._headless(
                            job, run_id, model, config, disturbance, (pose, task)
                        ),
                        ref={"run_id": run_id},
                    )
            except BaseException as exc:
                error = {"error": str(exc)}
                st.writer.call(lambda: st.store.runs.finish(run_id, "failed", outcome=error))
                self._release(run_id)
                raise
        return st.store.runs.get(run_id)

    def _verdict(
        self, model_id: int, info: dict[str, Any], model: Any, pose: FixturePose, task: Any
    ) -> dict[str, Any]:
        """The dry run's verdict with the jack at ``pose``: the one learning stored (at the
        default pose), else computed once per model and pose."""
        stored = (info.get("metadata") or {}).get("dry_run")
        if stored and pose.is_default:
            return stored
        key = (model_id, pose)
        verdict = self._st.dry_runs.get(key)
        if verdict is None:
            verdict = self._st.dry_runs[key] = dry_run_summary(model, pose, task)
        return verdict

    def _release(self, run_id: int) -> None:
        with self._lock:
            if self._active == run_id:
                self._active = None

    # -- stopping ---------------------------------------------------------------------

    def stop(self, run_id: int) -> dict[str, Any]:
        st = self._st
        info = st.store.runs.get(run_id)
        if info["kind"] == "experiment":
            raise Conflict(f"run {run_id} is an experiment; experiments run to their end")
        if not info["active"] or self._active != run_id:
            raise Conflict(f"run {run_id} is {info['status']}; only an active run can be stopped")
        if not st.sim.stop_run(run_id):
            job = st.jobs.find("run", run_id=run_id)
            if job is not None:
                job.stop_event.set()
        return st.store.runs.get(run_id)

    # -- the live run's listener (called in the simulation thread) ------------------

    def events(self, run_id: int, events: list[dict[str, Any]]) -> None:
        self._st.writer.submit(self._store_events, run_id, events)

    def progress(self, run_id: int, fraction: float) -> None:
        self._st.writer.submit(self._st.store.runs.update_progress, run_id, fraction)

    def done(self, run_id: int, result: ExecutionResult) -> None:
        self._st.writer.submit(self._finish, run_id, result)

    def aborted(self, run_id: int, reason: str, record: RunRecord | None) -> None:
        self._st.writer.submit(self._finish_aborted, run_id, reason, record)

    # -- store writes (writer thread or headless worker) ------------------------------

    def _store_events(self, run_id: int, events: list[dict[str, Any]]) -> None:
        runs = self._st.store.runs
        for t, kind, reason, extra in _event_rows(events):
            runs.add_event(run_id, t, kind, reason=reason, data=extra or None)

    def _finish(self, run_id: int, result: ExecutionResult) -> None:
        try:
            self._st.store.runs.finish(
                run_id,
                _STATUS[result.outcome],
                outcome=_outcome(result),
                traces=result.record.traces,
            )
        finally:
            self._release(run_id)

    def _finish_aborted(self, run_id: int, reason: str, record: RunRecord | None) -> None:
        runs = self._st.store.runs
        try:
            t = (
                float(record.traces["t"][-1])
                if record is not None and record.traces["t"].size
                else 0.0
            )
            runs.add_event(run_id, t, "aborted", reason=reason)
            runs.finish(
                run_id,
                "stopped",
                outcome={"outcome": "stopped", "success": False, "reason": reason},
                traces=None if record is None else record.traces,
            )
        finally:
            self._release(run_id)

    def _headless(
        self,
        job: Job,
        run_id: int,
        model: Any,
        config: ExecutionConfig,
        disturbance: Disturbance,
        where: tuple[FixturePose, Any],
    ) -> dict[str, Any]:
        """A headless run in a worker process (``where``: the jack pose and the task whose
        cell it runs in); its events and progress come back here
        and go through the store writer (in order), then the result."""
        st, runs = self._st, self._st.store.runs
        sent = [0]

        def on_progress(p: dict[str, Any]) -> None:
            job.report(p["progress"], p["phase"])
            if p["events"]:
                st.writer.submit(self._store_events, run_id, p["events"])
                sent[0] += len(p["events"])
            st.writer.submit(runs.update_progress, run_id, p["progress"])

        try:
            runs.mark_running(run_id)
            payload = {
                "learned": model,
                "pose": where[0],
                "task": where[1],
                "config": config,
                "disturbance": disturbance,
            }
            result: ExecutionResult = run_task(
                st.jobs.workers,
                "app.runtime.worker_tasks:headless_run",
                payload,
                on_progress=on_progress,
                stop=job.stop_event,
            )
            st.writer.call(self._store_events, run_id, result.record.events[sent[0] :])
            st.writer.call(self._finish, run_id, result)
            return {"run_id": run_id, "outcome": result.outcome}
        except CancelledError:
            # stopped before a worker took it up: a stop, not a failure
            if runs.get(run_id)["active"]:
                runs.finish(run_id, "stopped", outcome={"stopped": "before it started"})
            return {"run_id": run_id, "outcome": "stopped"}
        except BaseException as exc:
            if runs.get(run_id)["active"]:
                runs.finish(run_id, "failed", outcome={"error": f"{type(exc).__name__}: {exc}"})
            raise
        finally:
            self._release(run_id)


def _outcome(result: ExecutionResult) -> dict[str, Any]:
    return {k: v for k, v in result.summary.items() if k != "events"}


def wait_run(st: Core, run_id: int, timeout: float) -> dict[str, Any]:
    """Run (or experiment) ``run_id`` once it has ended, or after ``timeout`` seconds."""
    wait_until(lambda: not st.store.runs.get(run_id)["active"], timeout)
    return st.store.runs.get(run_id)


def run_out(
    st: Core, info: dict[str, Any], *, detail: bool = False, stride: int = 1
) -> dict[str, Any]:
    """A run as the API shows it: with events, traces and live state when ``detail``."""
    out = dict(info)
    out.pop("traces", None)
    snap_run = st.sim.snapshot().run
    if snap_run is not None and snap_run.get("run_id") == info["id"]:
        out["live"] = snap_run
        out["progress"] = max(float(info["progress"]), float(snap_run.get("progress", 0.0)))
    else:
        job = st.jobs.find("run", run_id=info["id"]) or st.jobs.find(
            "experiment", run_id=info["id"]
        )
        if job is not None and job.active:  # a finished job's id is no part of the run
            out["job_id"] = job.id
            out["live"] = {"phase": job.stage, "progress": job.progress}
            out["progress"] = max(float(info["progress"]), job.progress)
    if detail:
        out["events"] = st.store.runs.events(info["id"])
        traces = st.store.runs.traces(info["id"])
        out["traces"] = {k: np.asarray(v)[::stride].tolist() for k, v in traces.items()} or None
    return out
