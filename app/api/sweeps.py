"""Sweeps: ``POST /api/sweeps`` maps a model's robustness over a design of cases
(background); read, stop, resume, and export the rows as CSV.

The work is :mod:`app.services.sweeps`'; these routes parse and shape.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Response, status
from fastapi.responses import JSONResponse

from app.api.deps import StudioDep
from app.api.waiting import DEFAULT_WAIT_S, TimeoutQuery, WaitQuery, answer, started
from app.schemas import SweepIn, SweepOut
from app.services import sweeps

router = APIRouter(prefix="/api/sweeps", tags=["sweeps"])


@router.post(
    "",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=SweepOut,
    responses=started(SweepOut),
    summary="Run a model over a design of cases (background; returns at once)",
)
def start_sweep(
    body: SweepIn,
    st: StudioDep,
    response: Response,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """One headless execution of the model per case: a ``grid`` (every combination of
    each axis' values, a list or ``{min, max, num}``) or ``samples`` seeded ``random``
    draws (``{min, max}`` or a list), with ``fixed`` axes. Poll ``GET /api/sweeps/{id}``.
    422 for a bad design (no axis, an unknown one, a value out of range, over 100,000
    cases), with what is allowed; 429 while the sweep lane is full. ``Location`` is
    ``/api/sweeps/{id}``; ``wait=true`` answers 200 with the ended sweep (no rows)."""
    return _follow(sweeps.start_sweep(st, body), st, response, wait, timeout_s)


def _follow(
    out: dict[str, Any], st: StudioDep, response: Response, wait: bool, timeout_s: float
) -> dict[str, Any]:
    """The sweep ``out`` as a started sweep's answer (waited for with ``wait``)."""
    if wait:
        out = sweeps.wait_sweep(st, out["id"], timeout_s)
    answer(response, f"/api/sweeps/{out['id']}", waited=wait, ended=not out["active"])
    return out


@router.get("", response_model=list[SweepOut], summary="Sweeps, oldest first (without rows)")
def list_sweeps(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
) -> list[dict[str, Any]]:
    sid = None if session is None else st.session_id(session)
    return [sweeps.sweep_out(st, info) for info in st.store.sweeps.list(sid)]


@router.get("/{sweep_id}", response_model=SweepOut, summary="A sweep with its finished cases")
def get_sweep(
    sweep_id: int,
    st: StudioDep,
    rows: Annotated[bool, Query(description="include the finished cases' rows")] = True,
) -> dict[str, Any]:
    return sweeps.get_sweep(st, sweep_id, rows=rows)


@router.get(
    "/{sweep_id}/data",
    summary="A sweep's finished cases as CSV or JSON",
    responses={200: {"content": {"text/csv": {}, "application/json": {}}}},
)
def sweep_data(
    sweep_id: int,
    st: StudioDep,
    format: Annotated[  # noqa: A002 - the query parameter's public name
        Literal["csv", "json"], Query(description="file format")
    ] = "csv",
) -> Response:
    if format == "json":
        return JSONResponse(sweeps.get_sweep(st, sweep_id)["rows"])
    return Response(
        sweeps.sweep_csv(st, sweep_id),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="sweep-{sweep_id}.csv"'},
    )


@router.post(
    "/{sweep_id}/stop",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=SweepOut,
    summary="Stop an active sweep (its finished cases stay)",
)
def stop_sweep(sweep_id: int, st: StudioDep) -> dict[str, Any]:
    """Queued cases are dropped and running ones end within about a second; the sweep
    ends ``stopped``. 409 when it is not active."""
    return sweeps.stop_sweep(st, sweep_id)


@router.post(
    "/{sweep_id}/resume",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=SweepOut,
    responses=started(SweepOut),
    summary="Run the missing cases of a stopped, failed or interrupted sweep",
)
def resume_sweep(
    sweep_id: int,
    st: StudioDep,
    response: Response,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """As ``POST /api/sweeps`` answers (``Location``, ``wait=true``)."""
    return _follow(sweeps.resume_sweep(st, sweep_id), st, response, wait, timeout_s)
