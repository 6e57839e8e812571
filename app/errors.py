"""The studio's own errors: what went wrong and what is allowed, with no HTTP in them.

The packages raise their precise errors (``sim.errors.SimError``,
``learning.errors.LearningError``, ``app.store.errors.StoreError``); the studio's
own rooms below the front doors (the live thread, the services, the runtime) add
the few conditions that are about the studio rather than one package
(:class:`Conflict`: its state forbids it now; :class:`Busy`: a job lane is full;
:class:`ServiceUnavailable`: a part of it is not running...). Each carries a
machine-readable :attr:`~StudioError.code` and a message that says what was wrong
and what is allowed.

:func:`error_code` and :func:`error_detail` name any exception the same way for every
front door (a job's ``error_code``, the viewer's notifications, the REST body);
:func:`studio_fault` says whether the studio rather than the request failed (those
are logged). Only :mod:`app.api.errors` knows the HTTP status each becomes.

This module imports no framework; everything in ``app`` may import it.
"""

from __future__ import annotations

import re
from typing import ClassVar

from app.store.errors import AlreadyExists, InvalidRecord, NotFound, StoreError, StoreUnavailable
from learning.errors import LearningError
from sim.errors import SimError

__all__ = [
    "BadRequest",
    "Busy",
    "Conflict",
    "MalformedJson",
    "Missing",
    "PayloadTooLarge",
    "RecordingTooShort",
    "ServiceUnavailable",
    "StudioError",
    "Unauthorized",
    "Unprocessable",
    "UnsupportedMediaType",
    "error_code",
    "error_detail",
    "studio_fault",
]


class StudioError(Exception):
    """Base of the studio's own errors; :attr:`code` names the condition for machines,
    :attr:`detail` says what was wrong and what is allowed."""

    code: ClassVar[str] = "bad_request"

    def __init__(self, detail: str) -> None:
        super().__init__(detail)
        self.detail = detail


class BadRequest(StudioError):
    """The request cannot be read (e.g. an unparseable upload)."""


class MalformedJson(StudioError):
    """A body that should be JSON does not parse."""

    code = "malformed_json"


class Unauthorized(StudioError):
    """A change requested without the studio's bearer token."""

    code = "unauthorized"


class Missing(StudioError):
    """Something the request names does not exist (said with what does)."""

    code = "not_found"


class Conflict(StudioError):
    """The request is valid but the studio's state forbids it now (a run is active...)."""

    code = "conflict"


class PayloadTooLarge(StudioError):
    """The input is larger than the operation accepts."""

    code = "payload_too_large"


class UnsupportedMediaType(StudioError):
    """The input's content type is not one the operation reads."""

    code = "unsupported_media_type"


class Busy(StudioError):
    """A bounded job lane is full: nothing was started; retry after ``retry_after_s``."""

    code = "busy"

    def __init__(self, detail: str, retry_after_s: int = 5) -> None:
        super().__init__(detail)
        self.retry_after_s = retry_after_s


class Unprocessable(StudioError):
    """Well-formed but semantically invalid input."""

    code = "invalid_request"


class RecordingTooShort(Unprocessable):
    """A recording stopped with fewer than 2 samples: it is discarded (its row deleted),
    so ``GET /api/demos/{id}`` and its export answer 404 afterwards."""

    code = "recording_too_short"


class ServiceUnavailable(StudioError):
    """A part of the studio (the simulation thread, a feature) cannot serve the request."""

    code = "service_unavailable"


def _snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def error_code(exc: BaseException) -> str:
    """The machine-readable name of ``exc``: a studio error's :attr:`~StudioError.code`,
    ``not_found`` for a missing row, the snake case of a package error's class
    (``invalid_parameter``, ``store_full``...), ``store_error`` for another store
    failure, ``internal_error`` for anything unexpected."""
    if isinstance(exc, StudioError):
        return exc.code
    if isinstance(exc, NotFound):
        return "not_found"
    if isinstance(exc, StoreUnavailable | AlreadyExists | InvalidRecord):
        return _snake(type(exc).__name__)
    if isinstance(exc, StoreError):
        return "store_error"
    if isinstance(exc, SimError | LearningError):
        return _snake(type(exc).__name__)
    return "internal_error"


def error_detail(exc: BaseException) -> str:
    """What was wrong and what is allowed (an unexpected error says so and points at
    the server log)."""
    if isinstance(exc, StudioError):
        return exc.detail
    if error_code(exc) == "internal_error":
        return f"unexpected {type(exc).__name__}: {exc}; see the server log"
    return str(exc)


def studio_fault(exc: BaseException) -> bool:
    """Whether the studio, not the request, failed: a part not running, a store that
    cannot take the write, or an unexpected exception (the errors worth a log line)."""
    if isinstance(exc, StudioError):
        return isinstance(exc, ServiceUnavailable)
    if isinstance(exc, StoreError):
        return not isinstance(exc, NotFound | AlreadyExists | InvalidRecord)
    return not isinstance(exc, SimError | LearningError)
