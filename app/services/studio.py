"""The studio: :class:`Core` plus the stateful services both front doors share."""

from __future__ import annotations

from dataclasses import dataclass, field

from app.services.core import Core
from app.services.lease import TeachLease
from app.services.recordings import RecordingService
from app.services.runs import RunService

__all__ = ["Studio"]


@dataclass(eq=False)
class Studio(Core):
    """What the REST routes, the viser panel and the lifespan hold (one per process).

    Attributes:
        recordings: starts and stops the live recording.
        runs: starts, stops and records runs.
        lease: who holds control (one teacher at a time: a viser client or a page).
    """

    recordings: RecordingService = field(init=False)
    runs: RunService = field(init=False)
    lease: TeachLease = field(init=False)

    def __post_init__(self) -> None:
        self.recordings = RecordingService(self)
        self.runs = RunService(self)
        self.lease = TeachLease()
