"""The running studio's shared parts: :class:`Core` (store, simulation thread, writer, jobs).

Every service takes the core; :class:`~app.services.studio.Studio` adds the
stateful services (recordings, runs) on top. The composition root
(:mod:`app.server`) builds one per process.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any

from app.errors import Missing
from app.live import SimThread
from app.services.jobs import Jobs, StoreWriter
from app.settings import Settings
from app.store import NotFound, Store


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
class Core:
    """The running studio's shared parts (one per server process).

    Attributes:
        scene: the 3-D view's scene (``frames``, ``stop()``), None without viser.
        viser_server: the viser server, None without viser.
    """

    settings: Settings
    store: Store
    sim: SimThread
    writer: StoreWriter
    jobs: Jobs
    scene: Any = None
    viser_server: Any = None
    viser_url: str | None = None
    api_url: str | None = None
    started: float = field(default_factory=time.monotonic)
    sample: SampleStatus = field(default_factory=SampleStatus)
    #: Serialises the state-changing operations that check-then-act across the
    #: store and the simulation (recording start/stop, run start).
    control: threading.Lock = field(default_factory=threading.Lock)
    #: Dry-run verdicts by (model id, jack pose), for those learning did not store
    #: (models learned elsewhere, or a jack moved from its default pose).
    dry_runs: dict[tuple[int, Any], dict[str, Any]] = field(default_factory=dict)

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
