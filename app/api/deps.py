"""What every route needs: the running :class:`~app.services.Studio`.

The lifespan in :mod:`app.server` builds one and puts it on
``app.state.studio``; routes get it with the :data:`StudioDep` dependency.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from app.errors import ServiceUnavailable
from app.services.studio import Studio

__all__ = ["StudioDep", "studio"]


async def studio(request: Request) -> Studio:
    """FastAPI dependency: the running :class:`Studio` (503 while starting or stopping)."""
    found = getattr(request.app.state, "studio", None)
    if found is None:
        raise ServiceUnavailable("the studio is starting or stopping; try again in a moment")
    return found


StudioDep = Annotated[Studio, Depends(studio)]
