"""Experiments: the paper's Table 1 (insertion under fixture vibration), in the background.

Each experiment is a row of kind ``experiment`` in the runs table: ``queued``
-> ``running`` (with progress) -> ``succeeded`` with the table rows as its
outcome and every insertion's traces (named ``f<freq>_<controller>.<trace>``),
or ``failed``; a crash leaves it ``interrupted``. The insertions run headless,
each in its own cell, never in the live one.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Annotated, Any

from fastapi import APIRouter, Query, status

from app.api.context import StudioDep
from app.api.models import load_model
from app.api.runs import run_out
from app.jobs import Job
from app.schemas import RunOut, VibrationIn

if TYPE_CHECKING:
    from app.api.context import Studio

router = APIRouter(prefix="/api/experiments", tags=["experiments"])


def _vibration(st: Studio, job: Job, run_id: int, model: Any, body: VibrationIn) -> Any:
    from sim.experiments import vibration_experiment
    from sim.reference import Reference

    runs = st.store.runs
    last = [0.0]

    def progress(fraction: float) -> None:
        job.report(fraction, "inserting")
        if time.monotonic() - last[0] > 0.25 and fraction < 1.0:
            last[0] = time.monotonic()
            runs.update_progress(run_id, fraction)

    try:
        runs.mark_running(run_id)
        reference = Reference.from_model(model, st.sim.cell.config.timestep)
        result = vibration_experiment(
            reference,
            freqs=tuple(body.freqs_hz),
            amplitude=body.amplitude_mm * 1e-3,
            progress=progress,
            workers=1,
        )
        traces = {}
        for (freq, ctrl), res in result["results"].items():  # type: ignore[union-attr]
            for name, arr in res.record.traces.items():
                traces[f"f{freq:g}_{ctrl}.{name}"] = arr
        outcome = {"rows": result["rows"], "amplitude_m": result["amplitude_m"]}
        runs.finish(run_id, "succeeded", outcome=outcome, traces=traces)
        return {"run_id": run_id, "rows": result["rows"]}
    except BaseException as exc:
        if runs.get(run_id)["active"]:
            runs.finish(run_id, "failed", outcome={"error": f"{type(exc).__name__}: {exc}"})
        raise


@router.post(
    "/vibration",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=RunOut,
    summary="Table 1: insertions under vibration (background; returns at once)",
)
def vibration(body: VibrationIn, st: StudioDep) -> dict[str, Any]:
    """At each frequency [Hz] with amplitude [mm]: one insertion with admittance control
    and one with impedance only. Poll ``GET /api/experiments/{id}``; the outcome's
    ``rows`` are Table 1 (average Fx, Fy, Fz [N] over the insertion, peak |F| [N],
    success, stop, classification). 429 ``busy`` while another experiment is running."""
    info, model = load_model(st, body.model_id)
    session_id = info["session_id"] if body.session is None else st.session_id(body.session)
    with st.control:
        st.jobs.check_room("experiment")  # 429 busy: one experiment at a time
        run_id = st.store.runs.create(
            session_id, kind="experiment", model_id=body.model_id, params=body.model_dump()
        )
        st.jobs.submit(
            "experiment",
            lambda job: _vibration(st, job, run_id, model, body),
            ref={"run_id": run_id, "experiment": "vibration"},
        )
    return run_out(st, st.store.runs.get(run_id))


@router.get("", response_model=list[RunOut], summary="Experiments, oldest first")
def list_experiments(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
) -> list[dict[str, Any]]:
    sid = None if session is None else st.session_id(session)
    return [run_out(st, info) for info in st.store.runs.list(sid, kind="experiment")]


@router.get("/{run_id}", response_model=RunOut, summary="One experiment with its table")
def get_experiment(
    run_id: int,
    st: StudioDep,
    traces: Annotated[bool, Query(description="include every insertion's traces")] = False,
    stride: Annotated[int, Query(ge=1, le=1000)] = 1,
) -> dict[str, Any]:
    info = st.store.runs.get(run_id)
    if info["kind"] != "experiment":
        from app.errors import Missing

        raise Missing(f"run {run_id} is not an experiment; see GET /api/runs/{run_id}")
    out = run_out(st, info, detail=True, stride=stride)
    if not traces:
        out["traces"] = None
    return out
