"""The studio's HTTP errors: one handler turns every exception into ``{"error", "detail"}``.

The packages raise their own precise errors (``sim.errors.SimError``,
``learning.errors.LearningError``, ``app.store.errors.StoreError``, all with
messages that say what was wrong and what is allowed); the API layer adds the
few conditions that only exist at the edge (:class:`Conflict`,
:class:`PayloadTooLarge`, ...). :func:`error_response` is the one place that
maps them to a status and a machine-readable code:

====================================================  ======  =========================
exception                                             status  ``error``
====================================================  ======  =========================
malformed JSON body                                   400     ``malformed_json``
``RequestValidationError`` (pydantic)                 422     ``invalid_request``
``InvalidParameter``, ``InvalidDemonstration``,        422     snake case of the class
``UnsafeReference``, every ``LearningError``
``NotFound`` (store)                                  404     ``not_found``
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
import re
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.store.errors import AlreadyExists, InvalidRecord, NotFound, StoreError, StoreUnavailable
from learning.errors import LearningError
from sim.errors import RecorderError, SimError

log = logging.getLogger("lfd_studio.api")

__all__ = [
    "ApiError",
    "BadRequest",
    "Busy",
    "Conflict",
    "MalformedJson",
    "Missing",
    "PayloadTooLarge",
    "RecordingTooShort",
    "ServiceUnavailable",
    "Unauthorized",
    "Unprocessable",
    "UnsupportedMediaType",
    "allowed_methods",
    "error_json",
    "error_response",
    "install_error_handler",
]


class ApiError(Exception):
    """An error that exists only at the HTTP edge; ``status`` and ``code`` say how to answer."""

    status = 400
    code = "bad_request"

    def __init__(self, detail: str) -> None:
        super().__init__(detail)
        self.detail = detail

    @property
    def headers(self) -> dict[str, str] | None:
        """Extra response headers (``WWW-Authenticate``, ``Retry-After``)."""
        return None


class BadRequest(ApiError):
    """The request cannot be read (e.g. an unparseable upload)."""


class MalformedJson(ApiError):
    """A body that should be JSON does not parse."""

    code = "malformed_json"


class Unauthorized(ApiError):
    """A mutating request without the studio's bearer token."""

    status = 401
    code = "unauthorized"

    @property
    def headers(self) -> dict[str, str] | None:
        return {"WWW-Authenticate": "Bearer"}


class Missing(ApiError):
    """Something the request names does not exist (said with what does)."""

    status = 404
    code = "not_found"


class Conflict(ApiError):
    """The request is valid but the studio's state forbids it now (a run is active...)."""

    status = 409
    code = "conflict"


class PayloadTooLarge(ApiError):
    """The request body is larger than the endpoint accepts."""

    status = 413
    code = "payload_too_large"


class UnsupportedMediaType(ApiError):
    """The request body's content type is not one the endpoint reads."""

    status = 415
    code = "unsupported_media_type"


class Busy(ApiError):
    """A bounded job lane is full: nothing was started; retry after ``retry_after_s``."""

    status = 429
    code = "busy"

    def __init__(self, detail: str, retry_after_s: int = 5) -> None:
        super().__init__(detail)
        self.retry_after_s = retry_after_s

    @property
    def headers(self) -> dict[str, str] | None:
        return {"Retry-After": str(self.retry_after_s)}


class Unprocessable(ApiError):
    """Well-formed but semantically invalid input that only the API layer can judge."""

    status = 422
    code = "invalid_request"


class RecordingTooShort(Unprocessable):
    """A recording stopped with fewer than 2 samples: it is discarded (its row deleted),
    so ``GET /api/demos/{id}`` and its export answer 404 afterwards."""

    code = "recording_too_short"


class ServiceUnavailable(ApiError):
    """A part of the studio (the simulation thread, a feature) cannot serve the request."""

    status = 503
    code = "service_unavailable"


def _snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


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
    if isinstance(exc, ApiError):
        return exc.status, exc.code, exc.detail
    if isinstance(exc, RequestValidationError):
        return _validation_detail(exc)
    if isinstance(exc, StarletteHTTPException):
        code = {404: "not_found", 405: "method_not_allowed"}.get(exc.status_code, "http_error")
        return exc.status_code, code, str(exc.detail)
    if isinstance(exc, NotFound):
        return 404, "not_found", str(exc)
    if isinstance(exc, StoreUnavailable):
        return 503, _snake(type(exc).__name__), str(exc)
    if isinstance(exc, AlreadyExists | InvalidRecord):
        return 409, _snake(type(exc).__name__), str(exc)
    if isinstance(exc, StoreError):
        return 503, "store_error", str(exc)
    if isinstance(exc, SimError):
        # HandleNotHeld and RecorderError are about the studio's state, not the input.
        from sim.teaching.haptic import HandleNotHeld

        status = 409 if isinstance(exc, HandleNotHeld | RecorderError) else 422
        return status, _snake(type(exc).__name__), str(exc)
    if isinstance(exc, LearningError):
        return 422, _snake(type(exc).__name__), str(exc)
    return 500, "internal_error", f"unexpected {type(exc).__name__}: {exc}; see the server log"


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
    if status >= 500 and not isinstance(exc, ApiError | StoreError):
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
    headers: dict[str, str] | None = None
    if isinstance(exc, ApiError):
        headers = exc.headers
    elif isinstance(exc, StarletteHTTPException) and exc.headers:
        headers = dict(exc.headers)
    if status == 401 and headers is None:
        headers = {"WWW-Authenticate": "Bearer"}
    return JSONResponse({"error": code, "detail": detail}, status_code=status, headers=headers)


def install_error_handler(app: FastAPI) -> None:
    """Register :func:`error_response` (through one handler) for every exception family."""
    for cls in (
        ApiError,
        RequestValidationError,
        StarletteHTTPException,
        StoreError,
        SimError,
        LearningError,
        Exception,
    ):
        app.add_exception_handler(cls, _handle)
