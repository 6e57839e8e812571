"""The sweep service: run a stored model over a design of cases, in the background.

A sweep is a row of the ``sweeps`` table, ``queued`` -> ``running`` ->
``succeeded`` (every case has a row), ``stopped`` (asked to, or the studio
stopped) or ``failed``; a crash leaves it ``interrupted`` at the next start.
The "sweep" lane's thread drives a backend (:mod:`app.runtime.sweep_backends`);
the cases run in the studio's worker processes (``process``, sharing them with
learning and headless runs, behind those) or on Ray, and each finished case's
row comes back here and is written at once, so a crash keeps it. A resume runs
only the cases without a row.
"""

from __future__ import annotations

from typing import Any

from app.errors import Conflict
from app.runtime.sweep_backends import run_cases
from app.runtime.sweep_run import CaseDone, SweepRun
from app.runtime.worker_tasks import SweepModel, sweep_model
from app.schemas import SweepIn
from app.services.core import Core
from app.services.jobs import Job, wait_until
from app.services.models import load_model
from app.services.sweep_report import axes_of, to_csv
from app.services.tasks import check_model_task, session_task
from app.store import InvalidRecord
from sim.experiments.sweep import SweepDesign

__all__ = ["resume_sweep", "start_sweep", "stop_sweep", "sweep_csv", "sweep_out"]


def sweep_out(st: Core, info: dict[str, Any], *, rows: bool = False) -> dict[str, Any]:
    """A sweep as the API shows it: with its rows (by case index) when ``rows``."""
    out = {**info, "axes": axes_of(info["design"])}
    job = st.jobs.find("sweep", sweep_id=info["id"])
    if job is not None and job.active:  # a finished job's id is no part of the sweep
        out["job_id"] = job.id
    out["design"] = {k: v for k, v in info["design"].items() if k != "ray_address"}
    out["task"] = info["design"].get("task", "rj45")
    out["rows"] = None
    if rows:
        out["rows"] = info.get("rows")
    return out


def get_sweep(st: Core, sweep_id: int, *, rows: bool = True) -> dict[str, Any]:
    info = st.store.sweeps.get(sweep_id)
    if rows:
        info["rows"] = st.store.sweeps.rows(sweep_id)
    return sweep_out(st, info, rows=rows)


def wait_sweep(st: Core, sweep_id: int, timeout: float) -> dict[str, Any]:
    """Sweep ``sweep_id`` (without rows) once it has ended, or after ``timeout`` seconds."""
    wait_until(lambda: not st.store.sweeps.get(sweep_id)["active"], timeout)
    return get_sweep(st, sweep_id, rows=False)


def sweep_csv(st: Core, sweep_id: int) -> str:
    """The finished cases of sweep ``sweep_id`` as CSV (index, params, metrics)."""
    info = st.store.sweeps.get(sweep_id)
    design = SweepDesign.from_dict(_design_fields(info["design"]))
    params = [*design.axes, *design.fixed]
    return to_csv(st.store.sweeps.rows(sweep_id), params)


def _design_fields(stored: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in stored.items() if k not in ("ray_address", "task")}


def _check_backend(backend: str) -> None:
    if backend == "ray":
        from app.runtime.sweep_ray import require

        require()


def start_sweep(st: Core, body: SweepIn) -> dict[str, Any]:
    """Queue a sweep of model ``body.model_id`` (422 for a bad design, naming what is
    allowed; 409 for a model that is not ready; 429 when the sweep lane is full)."""
    design = SweepDesign.from_dict(body.design())
    _check_backend(body.backend)
    info, model = load_model(st, body.model_id)
    session_id = info["session_id"] if body.session is None else st.session_id(body.session)
    task = session_task(st, session_id)
    check_model_task(model, task, f"session {session_id}")
    stored = {**design.as_dict(), "task": task.name}
    if body.ray_address is not None:
        stored["ray_address"] = body.ray_address
    with st.control:
        st.jobs.check_room("sweep")
        sweep_id = st.store.sweeps.create(
            session_id,
            model_id=body.model_id,
            design=stored,
            backend=body.backend,
            cases=len(design),
        )
        model_ = sweep_model(model, task)
        _submit(st, sweep_id, design, model_, body.backend, body.ray_address)
    return get_sweep(st, sweep_id, rows=False)


def _submit(
    st: Core,
    sweep_id: int,
    design: SweepDesign,
    model: SweepModel,
    backend: str,
    ray_address: str | None,
) -> None:
    st.jobs.submit(
        "sweep",
        lambda job: _execute(st, job, sweep_id, design, model, backend, ray_address),
        ref={"sweep_id": sweep_id},
    )


def _execute(
    st: Core,
    job: Job,
    sweep_id: int,
    design: SweepDesign,
    model: SweepModel,
    backend: str,
    ray_address: str | None,
) -> dict[str, Any]:
    sweeps = st.store.sweeps
    try:
        sweeps.mark_running(sweep_id)
    except InvalidRecord:  # stopped while it waited in the lane
        return {"sweep_id": sweep_id, "status": sweeps.get(sweep_id)["status"]}
    total = len(design)
    done = sweeps.done_indices(sweep_id)
    todo = [i for i in range(total) if i not in done]
    count = [len(done)]
    job.report(count[0] / total, "running")

    def on_row(case: CaseDone) -> None:
        sweeps.add_row(sweep_id, case.row)
        count[0] += 1
        job.report(count[0] / total, "running")

    try:
        run_cases(
            backend,
            SweepRun(
                model=model,
                cases=design.cases(todo),
                on_row=on_row,
                should_stop=job.stop_event.is_set,
                pool=st.jobs.workers if backend == "process" else None,
                ray_address=ray_address or st.settings.ray_address,
                nice=None if st.jobs.workers is None else st.jobs.workers.nice,
            ),
        )
        status = "succeeded" if count[0] >= total else "stopped"
        sweeps.finish(sweep_id, status)
    except BaseException as exc:
        if sweeps.get(sweep_id)["active"]:
            sweeps.finish(sweep_id, "failed", error=f"{type(exc).__name__}: {exc}")
        raise
    return {"sweep_id": sweep_id, "status": status, "done": count[0]}


def stop_sweep(st: Core, sweep_id: int) -> dict[str, Any]:
    """Ask an active sweep to stop: queued cases are dropped, running ones end, the
    finished ones stay (409 when it is not active)."""
    info = st.store.sweeps.get(sweep_id)
    if not info["active"]:
        raise Conflict(f"sweep {sweep_id} is {info['status']}; only an active sweep can stop")
    job = st.jobs.find("sweep", sweep_id=sweep_id)
    with st.control:
        if job is not None:
            job.stop_event.set()
        if job is None or job.status == "queued":
            st.store.sweeps.finish(sweep_id, "stopped")
    return get_sweep(st, sweep_id, rows=False)


def resume_sweep(st: Core, sweep_id: int) -> dict[str, Any]:
    """Run the missing cases of a stopped, failed or interrupted sweep (409 otherwise)."""
    info = st.store.sweeps.get(sweep_id)
    if info["status"] not in ("stopped", "failed", "interrupted"):
        raise Conflict(
            f"sweep {sweep_id} is {info['status']}; only a stopped, failed or interrupted "
            "sweep can resume"
        )
    if info["model_id"] is None:
        raise Conflict(f"the model of sweep {sweep_id} was deleted; it cannot resume")
    design = SweepDesign.from_dict(_design_fields(info["design"]))
    _check_backend(info["backend"])
    _, model = load_model(st, info["model_id"])
    task = session_task(st, info["session_id"])
    with st.control:
        st.jobs.check_room("sweep")
        st.store.sweeps.reopen(sweep_id)
        ray_address = info["design"].get("ray_address")
        _submit(st, sweep_id, design, sweep_model(model, task), info["backend"], ray_address)
    return get_sweep(st, sweep_id, rows=False)
