"""The REST API under ``/api``: one router per resource family.

Every operation documents the error answers it can give (``{"error", "detail"}``,
:class:`app.schemas.ErrorOut`), so a client or a schema-driven fuzzer knows them
all from ``/openapi.json``.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.routing import APIRoute

from app.api import (
    demos,
    experiments,
    fixture,
    jobs,
    models,
    recordings,
    runs,
    sessions,
    sweeps,
    system,
    tasks,
    teach,
)

ROUTERS: tuple[APIRouter, ...] = (
    system.router,
    sessions.router,
    tasks.router,
    teach.router,
    fixture.router,
    recordings.router,
    demos.router,
    models.router,
    runs.router,
    experiments.router,
    jobs.router,
    sweeps.router,
)

__all__ = ["ROUTERS"]

#: Error answers by status: what each means at this API.
_ERRORS = {
    400: "malformed JSON body",
    401: "a change without the studio's bearer token (only when it has one)",
    404: "an id or session that does not exist",
    409: "the studio's state forbids it now (recording, a run active, a model not ready...)",
    413: "body or demonstration too large (see GET /api/health: limits)",
    415: "a body type the operation does not read",
    422: "a value out of range or the wrong type",
    429: "busy: a bounded job lane is full; retry after Retry-After seconds",
    503: "the studio is starting or stopping, or the store cannot be written",
}
_READ_ERRORS = (404, 422, 503)
#: Reads that can also be refused for the row's state: the file of a demonstration
#: still being recorded, of a model not ready (learning, failed, interrupted), the
#: dataset of a session with no demonstrations yet.
_READ_CONFLICTS = (
    "/api/demos/{demo_id}/data",
    "/api/models/{model_id}/data",
    "/api/models/{model_id}/skill",
    "/api/sessions/{session_id}/export",
)
_JOB_PATHS = (
    "/api/models",
    "/api/demos/synthesize",
    "/api/runs",
    "/api/experiments/vibration",
    "/api/sweeps",
    "/api/sweeps/{sweep_id}/resume",
)


def _document_errors(routers: tuple[APIRouter, ...]) -> None:
    from app.schemas import ErrorOut

    for router in routers:
        for route in router.routes:
            if not isinstance(route, APIRoute):
                continue
            methods = route.methods or set()
            codes: tuple[int, ...] = _READ_ERRORS
            if route.path_format in _READ_CONFLICTS:
                codes += (409,)
            if methods - {"GET", "HEAD"}:
                codes = (400, 401, 404, 409, 413, 422, 503)
                if route.path == "/api/demos":
                    codes += (415,)
                if route.path in _JOB_PATHS and "POST" in methods:
                    codes += (429,)
            for code in codes:
                doc: dict[str, Any] = {"model": ErrorOut, "description": _ERRORS[code]}
                route.responses.setdefault(code, doc)


_document_errors(ROUTERS)
