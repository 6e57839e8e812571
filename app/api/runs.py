"""Runs: ``POST /api/runs`` executes a model in the background; read, list and stop them.

The work is :class:`app.services.runs.RunService`'s; these routes parse and shape.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Response, status

from app.api.deps import StudioDep
from app.api.waiting import DEFAULT_WAIT_S, TimeoutQuery, WaitQuery, answer, started
from app.schemas import RunIn, RunOut
from app.services.runs import run_out, wait_run

router = APIRouter(prefix="/api/runs", tags=["runs"])


@router.post(
    "",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=RunOut,
    responses=started(RunOut),
    summary="Execute a model (background; returns at once)",
)
def start_run(
    body: RunIn,
    st: StudioDep,
    response: Response,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """Executes model ``model_id`` with admittance control (or impedance only) under the
    disturbance; 202 with the ``queued`` run (``Location``: ``/api/runs/{id}``), or with
    ``wait=true`` 200 with the ended run. 409 while another run is active or a recording
    is in progress; 422 when the dry run finds the reference unsafe (unless ``force``) or
    a value is out of range."""
    info = st.runs.start(body)
    if wait:
        info = wait_run(st, info["id"], timeout_s)
    answer(response, f"/api/runs/{info['id']}", waited=wait, ended=not info["active"])
    return run_out(st, info)


@router.get("", response_model=list[RunOut], summary="Runs and experiments, oldest first")
def list_runs(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
) -> list[dict[str, Any]]:
    sid = None if session is None else st.session_id(session)
    return [run_out(st, info) for info in st.store.runs.list(sid, kind="run")]


@router.get("/{run_id}", response_model=RunOut, summary="A run: status, progress, outcome...")
def get_run(
    run_id: int,
    st: StudioDep,
    traces: Annotated[bool, Query(description="include the recorded traces")] = True,
    stride: Annotated[int, Query(ge=1, le=1000, description="every stride-th trace sample")] = 1,
) -> dict[str, Any]:
    """Status, progress (0-1), outcome, events and traces (SI units, 100 Hz / stride):
    t [s], reference/command/position [m], force/expected_force [N], S, H, classes, R_c,
    amplitude [m], frequency [Hz], fixture [m], depth [m], latch."""
    info = st.store.runs.get(run_id)
    out = run_out(st, info, detail=True, stride=stride)
    if not traces:
        out["traces"] = None
    return out


@router.post(
    "/{run_id}/stop",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=RunOut,
    summary="Ask an active run for a safe stop",
)
def stop_run(run_id: int, st: StudioDep) -> dict[str, Any]:
    """The run holds, releases its feedforward force and backs off, then ends ``stopped``.
    409 when the run is not active."""
    return run_out(st, st.runs.stop(run_id))
