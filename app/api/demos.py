"""Demonstrations: list, read, delete, import, export, and scripted synthesis.

The work is :mod:`app.services.demos`' (shared with the viser panel); these
routes parse and shape.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request, Response, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse

from app import limits
from app.api.deps import StudioDep
from app.api.paths import id_segment
from app.api.waiting import DEFAULT_WAIT_S, TimeoutQuery, WaitQuery, answer, started
from app.errors import PayloadTooLarge, UnsupportedMediaType
from app.schemas import SESSION_DEFAULT, DemoOut, JobOut, SynthesizeIn
from app.services import demo_formats, demos
from app.services.core import Core
from sim.teaching.demonstration import Demonstration

#: ``{demo_id}``, but not the sibling route ``/synthesize`` (405 there, not 422).
_ID = id_segment("demo_id", "synthesize")

router = APIRouter(prefix="/api/demos", tags=["demonstrations"])

_NPZ_TYPES = ("application/octet-stream", "application/x-npz", "application/zip")
_IMPORT_BODY = {
    "requestBody": {
        "required": True,
        "description": "a demonstration as exported by GET /api/demos/{id}/data: JSON "
        "(application/json), CSV (text/csv) or the .npz of `lfd-studio demo synth` "
        "(application/octet-stream). Beyond the schema (422 `invalid_demonstration`): "
        "every array has the same number of samples and `t` strictly increases; a CSV "
        "has the exported header, an .npz the exported arrays",
        "content": {
            "application/json": {"schema": demo_formats.json_schema()},
            "text/csv": {"schema": {"type": "string"}},
            "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
        },
    }
}


def _session_filter(st: Core, session: str | None) -> int | None:
    return None if session is None else st.session_id(session)


@router.get("", response_model=list[DemoOut], summary="Demonstrations, oldest first")
def list_demos(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
    status: Annotated[
        Literal["recording", "complete", "incomplete"] | None, Query(description="only this status")
    ] = None,
) -> list[dict[str, Any]]:
    return st.store.demonstrations.list(_session_filter(st, session), status=status)


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=DemoOut,
    summary="Import a demonstration (JSON, CSV or NPZ)",
    openapi_extra=_IMPORT_BODY,
)
async def import_demo(
    request: Request,
    st: StudioDep,
    session: Annotated[str, Query(description="session name")] = SESSION_DEFAULT,
    name: Annotated[str | None, Query(min_length=1, max_length=100)] = None,
) -> dict[str, Any]:
    """The body's ``Content-Type`` says the format; 413 above 64 MiB or 200,000 samples
    (an ``.npz`` may expand to at most ~39 MB), 415 for another type, 422 when the file
    is corrupt or truncated or its arrays are malformed (shapes, NaN, non-increasing time)."""
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind not in ("application/json", "text/csv", *_NPZ_TYPES):
        raise UnsupportedMediaType(
            f"Content-Type {kind or '(none)'!r} is not a demonstration format; use "
            "application/json, text/csv or application/octet-stream (.npz)"
        )
    data = await read_limited(request, limits.MAX_UPLOAD)

    return await run_in_threadpool(demos.import_demo, st, kind, data, session, name)


async def read_limited(request: Request, limit: int) -> bytes:
    """The request body, 413 as soon as it passes ``limit`` bytes."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise PayloadTooLarge(f"the body has {int(declared)} bytes; at most {limit} are accepted")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise PayloadTooLarge(f"the body is larger than {limit} bytes, the most accepted")
        chunks.append(chunk)
    return b"".join(chunks)


@router.post(
    "/synthesize",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=JobOut,
    responses=started(JobOut),
    summary="Synthesise scripted demonstrations in the background",
)
def synthesize_demos(
    st: StudioDep,
    response: Response,
    body: SynthesizeIn | None = None,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """The scripted human-like demonstrator drives the same haptic path as a person,
    headless in a worker's own cell (not the live one). Poll ``GET /api/jobs/{id}``
    (``Location``); its result lists the new demonstration ids; ``wait=true`` answers
    200 with the ended job. Every field has a default: no body is ``{}``. 429 ``busy``
    when the synthesis lane is full (1 running, 4 waiting)."""
    job = demos.start_synthesis(st, body or SynthesizeIn.model_validate({}))
    if wait:
        job = demos.wait_job(st, job["id"], timeout_s)
    ended = job["status"] not in ("queued", "running")
    answer(response, f"/api/jobs/{job['id']}", waited=wait, ended=ended)
    return job


@router.get(f"/{_ID}", response_model=DemoOut, summary="One demonstration's summary")
def get_demo(demo_id: int, st: StudioDep) -> dict[str, Any]:
    return st.store.demonstrations.info(demo_id)


@router.delete(f"/{_ID}", status_code=status.HTTP_204_NO_CONTENT, summary="Delete a demonstration")
def delete_demo(demo_id: int, st: StudioDep) -> Response:
    """409 while it is being recorded. Models learned from it keep their own arrays."""
    demos.delete_demo(st, demo_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    f"/{_ID}/data",
    summary="Export a demonstration's arrays (csv, npz or json)",
    responses={200: {"content": {"text/csv": {}, "application/octet-stream": {}}}},
)
def export_demo(
    demo_id: int,
    st: StudioDep,
    format: Annotated[  # noqa: A002 - the query parameter's public name
        Literal["csv", "npz", "json"], Query(description="file format")
    ] = "json",
) -> Response:
    """Arrays in SI units (t [s], position [m], orientation wxyz, force [N], torque [N m],
    handle [m], fixture [m], depth [m], latch 0/1) plus the metadata; re-import with
    ``POST /api/demos`` (NPZ and JSON exactly, CSV to the printed digits). 404 for an
    unknown id, which includes a recording discarded at its stop (422
    ``recording_too_short``: fewer than 2 samples, nothing kept); 409 while it is
    still being recorded."""
    info, demo = st.store.demonstrations.get(demo_id)
    return _export(info, demo, format)


def _export(info: dict[str, Any], demo: Demonstration, fmt: str) -> Response:
    stem = f"demo_{info['id']:04d}"
    if fmt == "npz":
        return Response(
            demo.to_npz_bytes(),
            media_type="application/octet-stream",
            headers={"Content-Disposition": f'attachment; filename="{stem}.npz"'},
        )
    if fmt == "csv":
        return Response(
            demo_formats.to_csv(demo),
            media_type="text/csv",
            headers={"Content-Disposition": f'attachment; filename="{stem}.csv"'},
        )
    return JSONResponse(demo_formats.to_json(demo))
