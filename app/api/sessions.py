"""Sessions: named groups of demonstrations, models and runs; a session's demonstrations
in and out as datasets (LeRobot v3.0, robomimic HDF5, CSV, NPZ)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from app import limits
from app.api.demos import read_limited
from app.api.deps import StudioDep
from app.schemas import ActiveOut, DemoOut, SessionIn, SessionOut
from app.services import demos, live_task, tasks

router = APIRouter(prefix="/api/sessions", tags=["sessions"])


@router.get("", response_model=list[SessionOut], summary="Every session, oldest first")
def list_sessions(st: StudioDep) -> list[dict[str, Any]]:
    return st.store.sessions.list()


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=SessionOut,
    summary="Create a session",
)
def create_session(body: SessionIn, st: StudioDep) -> dict[str, Any]:
    """409 ``already_exists`` when the name is taken; 422 for an unknown ``task``, naming
    the tasks there are."""
    task = tasks.resolve(st.store, body.task)
    return st.store.sessions.get(st.store.sessions.create(body.name, task.name))


@router.get("/{session_id}", response_model=SessionOut, summary="One session")
def get_session(session_id: int, st: StudioDep) -> dict[str, Any]:
    return st.store.sessions.get(session_id)


@router.post(
    "/{session_id}/activate",
    response_model=ActiveOut,
    summary="Teach in this session: the live cell becomes its task's",
)
def activate_session(session_id: int, st: StudioDep) -> dict[str, Any]:
    """The page calls it when the teacher chooses a session: the live cell (and the 3-D
    view, its camera presets) is rebuilt for the session's task when it holds another
    one, and stays as it is otherwise. 409 while a recording or a run is in progress
    (the cell they use cannot change under them)."""
    return live_task.activate(st, session_id)


@router.get(
    "/{session_id}/export",
    summary="Export a session's demonstrations as a dataset",
    responses={200: {"content": {"application/zip": {}, "application/x-hdf5": {}}}},
)
def export_session(
    session_id: int,
    st: StudioDep,
    format: Annotated[  # noqa: A002 - the query parameter's public name
        Literal["lerobot", "robomimic", "csv", "npz"], Query(description="dataset format")
    ],
    fps: Annotated[
        int | None,
        Query(
            ge=1,
            le=1000,
            description="lerobot: frame rate to resample to (default: recorded); the other "
            "formats keep the recorded rate and do not read it",
        ),
    ] = None,
    demo_ids: Annotated[
        list[int] | None,
        Query(description="only these demonstrations of the session, in this order (repeat)"),
    ] = None,
) -> Response:
    """Every demonstration of the session, oldest first, or those of ``demo_ids``
    (``?demo_ids=3&demo_ids=5``): ``lerobot`` a zip of a LeRobot v3.0 dataset folder,
    ``robomimic`` one HDF5 file, ``csv`` / ``npz`` a zip of one file per demonstration
    (``npz``: the folder ``lfd-studio demo synth`` writes). See docs/formats.md. 404 for
    an unknown session or ids that are not its demonstrations, 409 when it has none."""
    rate = fps if format == "lerobot" else None  # only a LeRobot dataset states its fps
    content, name, media = demos.export_session(st, session_id, format, rate, demo_ids)
    return Response(
        content, media_type=media, headers={"Content-Disposition": f'attachment; filename="{name}"'}
    )


@router.post(
    "/{session_id}/import",
    status_code=status.HTTP_201_CREATED,
    response_model=list[DemoOut],
    summary="Import a dataset's demonstrations into a session",
    openapi_extra={
        "requestBody": {
            "required": True,
            "description": "lerobot: a zip of a LeRobot v3.0 dataset folder; robomimic: "
            "the HDF5 file",
            "content": {
                "application/zip": {"schema": {"type": "string", "format": "binary"}},
                "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
            },
        }
    },
)
async def import_dataset(
    session_id: int,
    request: Request,
    st: StudioDep,
    format: Annotated[  # noqa: A002 - the query parameter's public name
        Literal["lerobot", "robomimic"], Query(description="dataset format")
    ],
) -> list[dict[str, Any]]:
    """All the file's demonstrations or none: a file without what learning needs (the
    TCP pose, the wrist force, a time base), truncated or corrupt is 422
    ``invalid_demonstration`` naming what is missing, and nothing is stored. 413 above
    64 MiB."""
    data = await read_limited(request, limits.MAX_UPLOAD)
    return await run_in_threadpool(demos.import_dataset, st, session_id, format, data)
