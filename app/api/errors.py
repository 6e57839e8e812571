"""The studio's HTTP errors: one handler turns every exception into ``{"error", "detail"}``.

Below the front doors every error is the domain's (:mod:`app.errors`,
``sim.errors``, ``learning.errors``, ``app.store.errors``) and names itself
(:func:`app.errors.error_code`, :func:`app.errors.error_detail`); this module is the
one place that maps them to an HTTP status (:data:`STATUS`) and the JSON body:

====================================================  ======  =========================
exception                                             status  ``error``
====================================================  ======  =========================
malformed JSON body                                   400     ``malformed_json``
``RequestValidationError`` (pydantic)                 422     ``invalid_request``
``InvalidParameter``, ``InvalidDemonstration``,        422     snake case of the class
``UnsafeReference``, every ``LearningError``
``NotFound`` (store), ``Missing``                     404     ``not_found``
``HandleNotHeld``, ``RecorderError``, ``Conflict``,    409     snake case of the class
``AlreadyExists``, ``InvalidRecord``
``Unauthorized``                                      401     ``unauthorized``
``PayloadTooLarge``                                   413     ``payload_too_large``
``UnsupportedMediaType``                              415     ``unsupported_media_type``
``RecordingTooShort`` (fewer than 2 samples at stop)   422     ``recording_too_short``
a known path with another method                      405     ``method_not_allowed``
``Busy`` (a job lane is full; ``Retry-After``)         429     ``busy``
``StoreUnavailable``, ``ServiceUnavailable``           503     snake case of the class
anything else                                         500     ``internal_error``
====================================================  ======  =========================

A 405 carries ``Allow`` with every method the path has (all its routes, not only
the first one the router found), a 401 ``WWW-Authenticate: Bearer``, a 429
``Retry-After``.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.errors import (
    BadRequest,
    Busy,
    Conflict,
    MalformedJson,
    Missing,
    PayloadTooLarge,
    ServiceUnavailable,
    StudioError,
    Unauthorized,
    Unprocessable,
    UnsupportedMediaType,
    error_code,
    error_detail,
)
from app.store.errors import AlreadyExists, InvalidRecord, NotFound, StoreError
from learning.errors import LearningError
from sim.errors import RecorderError, SimError
from sim.teaching.haptic import HandleNotHeld

log = logging.getLogger("lfd_studio.api")

__all__ = ["STATUS", "allowed_methods", "error_json", "error_response", "install_error_handler"]

#: The HTTP status of each family of errors, the most specific first (the first class
#: an exception is an instance of decides); anything else is a 500. HandleNotHeld and
#: RecorderError are about the studio's state, not the input.
STATUS: tuple[tuple[type[BaseException], int], ...] = (
    (MalformedJson, 400),
    (BadRequest, 400),
    (Unauthorized, 401),
    (Missing, 404),
    (NotFound, 404),
    (Conflict, 409),
    (AlreadyExists, 409),
    (InvalidRecord, 409),
    (HandleNotHeld, 409),
    (RecorderError, 409),
    (PayloadTooLarge, 413),
    (UnsupportedMediaType, 415),
    (Unprocessable, 422),
    (SimError, 422),
    (LearningError, 422),
    (Busy, 429),
    (ServiceUnavailable, 503),
    (StoreError, 503),
    (StudioError, 400),
)


def _location(loc: tuple[Any, ...]) -> str:
    parts = [str(p) for p in loc if p not in ("body",)] or ["body"]
    return ".".join(parts)


def _validation_detail(exc: RequestValidationError) -> tuple[int, str, str]:
    errors = list(exc.errors())
    if any(e.get("type") == "json_invalid" for e in errors):
        e = next(e for e in errors if e.get("type") == "json_invalid")
        ctx = e.get("ctx", {}) or {}
        where = f" at position {e['loc'][-1]}" if len(e.get("loc", ())) > 1 else ""
        reason = ctx.get("error", "invalid JSON")
        return (
            400,
            "malformed_json",
            f"the request body is not valid JSON{where}: {reason}; send a JSON object",
        )
    parts = []
    for e in errors[:10]:
        msg = str(e.get("msg", "invalid"))
        got = e.get("input")
        shown = "" if isinstance(got, dict | list) or got is None else f" (got {got!r})"
        parts.append(f"{_location(tuple(e.get('loc', ())))}: {msg}{shown}")
    if len(errors) > 10:
        parts.append(f"... and {len(errors) - 10} more")
    return 422, "invalid_request", "; ".join(parts)


def error_response(exc: BaseException) -> tuple[int, str, str]:
    """``(status, code, detail)`` for any exception (the single mapping of the studio)."""
    if isinstance(exc, RequestValidationError):
        return _validation_detail(exc)
    if isinstance(exc, StarletteHTTPException):
        code = {404: "not_found", 405: "method_not_allowed"}.get(exc.status_code, "http_error")
        return exc.status_code, code, str(exc.detail)
    status = next((s for cls, s in STATUS if isinstance(exc, cls)), 500)
    return status, error_code(exc), error_detail(exc)


def _headers(exc: BaseException, status: int) -> dict[str, str] | None:
    """Busy's Retry-After, a 401's WWW-Authenticate, Starlette's own (a 405's Allow)."""
    if isinstance(exc, Busy):
        return {"Retry-After": str(exc.retry_after_s)}
    if isinstance(exc, StarletteHTTPException) and exc.headers:
        return dict(exc.headers)
    if status == 401:
        return {"WWW-Authenticate": "Bearer"}
    return None


#: The methods a 405's ``Allow`` may name.
_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def allowed_methods(routes: list[Any], scope: dict[str, Any]) -> list[str]:
    """Every method some route fully matches for the request's path: the ``Allow`` of a
    405. (Starlette's router names only the first route it finds, but a path such as
    ``/api/demos`` has one route per method.)"""
    from starlette.routing import Match

    allowed = []
    for method in _METHODS:
        probe = {**scope, "method": method}
        if any(route.matches(probe)[0] is Match.FULL for route in routes):
            allowed.append(method)
    return allowed


async def _handle(request: Request, exc: Exception) -> JSONResponse:
    status, code, detail = error_response(exc)
    if status >= 500 and not isinstance(exc, StudioError | StoreError):
        log.error("%s %s failed", request.method, request.url.path, exc_info=exc)
    if status == 405:
        allow = allowed_methods(request.app.router.routes, dict(request.scope))
        detail = (
            f"Method Not Allowed: {request.method} {request.url.path}; "
            f"this path allows {', '.join(allow) or 'no method'}"
        )
        return JSONResponse(
            {"error": code, "detail": detail}, status_code=405, headers={"Allow": ", ".join(allow)}
        )
    return error_json(exc)


def error_json(exc: BaseException) -> JSONResponse:
    """The ``{"error", "detail"}`` response of ``exc`` (with its headers: Retry-After,
    WWW-Authenticate, and Starlette's own, such as a 405's Allow)."""
    status, code, detail = error_response(exc)
    return JSONResponse(
        {"error": code, "detail": detail}, status_code=status, headers=_headers(exc, status)
    )


def install_error_handler(app: FastAPI) -> None:
    """Register :func:`error_response` (through one handler) for every exception family."""
    for cls in (
        StudioError,
        RequestValidationError,
        StarletteHTTPException,
        StoreError,
        SimError,
        LearningError,
        Exception,
    ):
        app.add_exception_handler(cls, _handle)
