"""What every route needs: the :class:`Studio` (store, simulation thread, writer, jobs).

The lifespan in :mod:`app.server` builds one :class:`Studio` and puts it on
``app.state.studio``; routes get it with the :func:`studio` dependency.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Any

from fastapi import Depends, Request

from app.errors import Missing, ServiceUnavailable
from app.store import NotFound, Store

if TYPE_CHECKING:
    from app.api.recordings import RecordingService
    from app.api.runs import RunService
    from app.jobs import Jobs, StoreWriter
    from app.scene import StudioScene
    from app.server import Settings
    from app.simthread import SimThread


@dataclass(eq=False)
class SampleStatus:
    """The first-start sample session: "skipped", "pending", "running", "done" or "failed"."""

    status: str = "skipped"
    progress: float = 0.0
    demos: int = 0
    error: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "progress": round(self.progress, 3),
            "demos": self.demos,
            "error": self.error,
        }


@dataclass(eq=False)
class Studio:
    """The running studio's parts (one per server process)."""

    settings: Settings
    store: Store
    sim: SimThread
    writer: StoreWriter
    jobs: Jobs
    recordings: RecordingService
    runs: RunService
    scene: StudioScene | None = None
    viser_server: Any = None
    viser_url: str | None = None
    api_url: str | None = None
    started: float = field(default_factory=time.monotonic)
    sample: SampleStatus = field(default_factory=SampleStatus)
    #: Serialises the state-changing operations that check-then-act across the
    #: store and the simulation (recording start/stop, run start).
    control: threading.Lock = field(default_factory=threading.Lock)
    #: Dry-run verdicts of models learned elsewhere, by model id.
    dry_runs: dict[int, dict[str, Any]] = field(default_factory=dict)

    def session_id(self, name: str) -> int:
        """The id of the session called ``name``; 404 naming the sessions that exist."""
        try:
            return int(self.store.sessions.by_name(name)["id"])
        except NotFound:
            names = [s["name"] for s in self.store.sessions.list()]
            raise Missing(
                f"session {name!r} not found; existing sessions: {names} "
                "(create one with POST /api/sessions)"
            ) from None


async def studio(request: Request) -> Studio:
    """FastAPI dependency: the running :class:`Studio`."""
    found = getattr(request.app.state, "studio", None)
    if found is None:
        raise ServiceUnavailable("the studio is starting or stopping; try again in a moment")
    return found


StudioDep = Annotated[Studio, Depends(studio)]
