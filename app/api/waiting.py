"""Requests that start work answer at once; a script may ask to wait (``?wait=true``).

Learning, synthesis, runs, experiments and sweeps run in the background
(:mod:`app.services.jobs`). Their ``POST`` answers ``202 Accepted`` within about a
second, cold worker pool or not, with a ``Location`` header to follow (the
resource, or ``/api/jobs/{id}`` for synthesis) and the resource in its ``queued``,
``running`` or ``learning`` state, its job's id in ``job_id``. With
``?wait=true`` the answer waits until the work has ended or ``timeout_s`` has
passed, whichever is first: ended, it is the finished resource (``201`` for a
model, ``200`` otherwise); not yet, the same ``202`` as without waiting.
docs/jobs.md says it for users.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import Query, Response, status

__all__ = ["DEFAULT_WAIT_S", "MAX_WAIT_S", "TimeoutQuery", "WaitQuery", "answer", "started"]

#: The longest ``?wait=true`` waits [s] (``timeout_s`` is at most this).
MAX_WAIT_S = 600.0
#: How long ``?wait=true`` waits when ``timeout_s`` is not given [s].
DEFAULT_WAIT_S = 300.0

WaitQuery = Annotated[
    bool,
    Query(
        description="answer when the work has ended (or after timeout_s, then 202 as "
        "without it); default: at once (202 with Location)"
    ),
]
TimeoutQuery = Annotated[
    float,
    Query(
        gt=0.0,
        le=MAX_WAIT_S,
        allow_inf_nan=False,
        description=f"how long wait=true waits at most [s], up to {MAX_WAIT_S:g} "
        f"(default {DEFAULT_WAIT_S:g})",
    ),
]


def started(model: Any, ended_status: int = 200) -> dict[int | str, dict[str, Any]]:
    """The answers an operation that starts work documents: 202 with ``Location``, and
    ``ended_status`` with ``model`` (wait=true, ended in time)."""
    return {
        ended_status: {"model": model, "description": "ended (wait=true, within timeout_s)"},
        202: {
            "model": model,
            "description": "accepted: the work goes on in the background; follow Location "
            "(also the answer of wait=true when timeout_s passed first)",
            "headers": {
                "Location": {"description": "where to follow it", "schema": {"type": "string"}}
            },
        },
    }


def answer(
    response: Response, location: str, *, waited: bool, ended: bool, ended_status: int = 200
) -> None:
    """Set ``response``'s status: ``ended_status`` when the request ``waited`` and the work
    has ended, else 202 with ``Location`` (the path to follow)."""
    if waited and ended:
        response.status_code = ended_status
        return
    response.status_code = status.HTTP_202_ACCEPTED
    response.headers["Location"] = location
