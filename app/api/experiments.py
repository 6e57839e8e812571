"""Experiments: ``POST /api/experiments/vibration`` runs the paper's Table 1 in the background.

The work is :mod:`app.services.experiments`'; these routes parse and shape.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Response, status

from app.api.deps import StudioDep
from app.api.paths import id_segment
from app.api.waiting import DEFAULT_WAIT_S, TimeoutQuery, WaitQuery, answer, started
from app.errors import Missing
from app.schemas import RunOut, VibrationIn
from app.services import experiments
from app.services.runs import run_out, wait_run

#: ``{run_id}``, but not the sibling route ``/vibration`` (405 there, not 422).
_ID = id_segment("run_id", "vibration")

router = APIRouter(prefix="/api/experiments", tags=["experiments"])


@router.post(
    "/vibration",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=RunOut,
    responses=started(RunOut),
    summary="Table 1: insertions under vibration (background; returns at once)",
)
def vibration(
    body: VibrationIn,
    st: StudioDep,
    response: Response,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """At each frequency [Hz] with amplitude [mm]: one insertion with admittance control
    and one with impedance only. Poll ``GET /api/experiments/{id}``; the outcome's
    ``rows`` are Table 1 (average Fx, Fy, Fz [N] over the insertion, peak |F| [N],
    success, stop, classification); ``Location`` is ``/api/experiments/{id}``, and
    ``wait=true`` answers 200 with the ended experiment. 429 ``busy`` while another
    experiment is running."""
    out = experiments.start_vibration(st, body)
    if wait:
        out = run_out(st, wait_run(st, out["id"], timeout_s))
    answer(response, f"/api/experiments/{out['id']}", waited=wait, ended=not out["active"])
    return out


@router.get("", response_model=list[RunOut], summary="Experiments, oldest first")
def list_experiments(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
) -> list[dict[str, Any]]:
    sid = None if session is None else st.session_id(session)
    return [run_out(st, info) for info in st.store.runs.list(sid, kind="experiment")]


@router.get(f"/{_ID}", response_model=RunOut, summary="One experiment with its table")
def get_experiment(
    run_id: int,
    st: StudioDep,
    traces: Annotated[bool, Query(description="include every insertion's traces")] = False,
    stride: Annotated[int, Query(ge=1, le=1000)] = 1,
) -> dict[str, Any]:
    info = st.store.runs.get(run_id)
    if info["kind"] != "experiment":
        raise Missing(f"run {run_id} is not an experiment; see GET /api/runs/{run_id}")
    out = run_out(st, info, detail=True, stride=stride)
    if not traces:
        out["traces"] = None
    return out
