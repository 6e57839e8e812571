"""What every route needs: the running :class:`~app.services.Studio`.

The lifespan in :mod:`app.server` builds one and puts it on
``app.state.studio``; routes get it with the :data:`StudioDep` dependency.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Header, Request

from app.errors import ServiceUnavailable
from app.services.lease import SEAT_HEADER
from app.services.studio import Studio

__all__ = ["SeatDep", "StudioDep", "studio"]


async def studio(request: Request) -> Studio:
    """FastAPI dependency: the running :class:`Studio` (503 while starting or stopping)."""
    found = getattr(request.app.state, "studio", None)
    if found is None:
        raise ServiceUnavailable("the studio is starting or stopping; try again in a moment")
    return found


StudioDep = Annotated[Studio, Depends(studio)]

#: The ``X-Studio-Seat`` header of a page's device request (:mod:`app.services.lease`).
SeatDep = Annotated[
    str | None,
    Header(
        alias=SEAT_HEADER,
        max_length=64,
        description="the page's seat: the request needs control (409 otherwise); "
        "absent: not leased",
    ),
]
