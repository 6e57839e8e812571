"""The control lease: one teacher drives the live cell at a time, the others watch.

Every teaching device names a *seat*: a viser client (its gizmo; the studio page's
embedded view shares the page's seat) or a studio page (its gamepad, SpaceMouse or
keyboard, through ``/api/teach/*`` with the ``X-Studio-Seat`` header). The seat that
holds the lease moves the robot; every other seat is refused (409) or ignored. A viser
client holds it until it gives it back or disconnects; a page holds it for
:data:`PAGE_TTL_S` after its last leased request, so a closed or frozen page frees it
by itself. REST calls that name no seat (scripts, benchmarks) are not leased.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from app.errors import Conflict

__all__ = ["PAGE_TTL_S", "SEAT_HEADER", "Lease", "TeachLease"]

#: A page's lease lapses this long after its last leased request [s] (the page renews it
#: at least every second while it holds it).
PAGE_TTL_S = 5.0
#: The request header that names a page's seat.
SEAT_HEADER = "X-Studio-Seat"


@dataclass(frozen=True, kw_only=True)
class Lease:
    """Who holds control: ``seat`` (its key), ``name`` (how the pages name it) and when
    it lapses (``expires``, ``time.monotonic()`` seconds; ``inf`` for a viser client)."""

    seat: str
    name: str
    expires: float


class TeachLease:
    """The one lease of a studio (thread-safe). ``version`` grows on every change, so
    views redraw only then.

    Args:
        clock: monotonic seconds (a test may pass its own).
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self._lease: Lease | None = None
        self.version = 0

    def current(self) -> Lease | None:
        """The live lease, or None when control is free (a lapsed one is dropped)."""
        with self._lock:
            return self._live()

    def _live(self) -> Lease | None:
        lease = self._lease
        if lease is not None and lease.expires <= self._clock():
            self._lease = None
            self.version += 1
            return None
        return lease

    @property
    def holder(self) -> str | None:
        """The holder's name, or None when control is free."""
        lease = self.current()
        return None if lease is None else lease.name

    def has(self, seat: str | None) -> bool:
        """Whether ``seat`` holds control (None never does)."""
        lease = self.current()
        return seat is not None and lease is not None and lease.seat == seat

    def take(self, seat: str, name: str, ttl: float | None = None) -> bool:
        """Give control to ``seat`` when it is free or already its own, for ``ttl``
        seconds from now (None: until released); a holder's lease is only ever extended.
        Returns whether ``seat`` holds it now."""
        with self._lock:
            lease = self._live()
            if lease is not None and lease.seat != seat:
                return False
            until = math.inf if ttl is None else self._clock() + ttl
            if lease is None:
                self._lease = Lease(seat=seat, name=name, expires=until)
                self.version += 1
            else:
                self._lease = Lease(seat=seat, name=lease.name, expires=max(until, lease.expires))
            return True

    def release(self, seat: str) -> bool:
        """Free control if ``seat`` holds it; returns whether it did."""
        with self._lock:
            lease = self._live()
            if lease is None or lease.seat != seat:
                return False
            self._lease = None
            self.version += 1
            return True

    def give_back(self, seat: str) -> bool:
        """A page lets go: free control if ``seat`` holds a page lease (one its embedded
        view holds stays taken, until that view gives it back). Returns whether it did."""
        with self._lock:
            lease = self._live()
            if lease is None or lease.seat != seat or not math.isfinite(lease.expires):
                return False
            self._lease = None
            self.version += 1
            return True

    def require(self, seat: str | None, action: str) -> None:
        """For a request from ``seat``: renew its page lease, or raise :class:`Conflict`
        naming the holder. A request with no seat is not leased (returns at once)."""
        if seat is None:
            return
        with self._lock:
            lease = self._live()
            if lease is not None and lease.seat == seat:
                if math.isfinite(lease.expires):
                    expires = max(lease.expires, self._clock() + PAGE_TTL_S)
                    self._lease = Lease(seat=seat, name=lease.name, expires=expires)
                return
        who = "nobody" if lease is None else lease.name
        raise Conflict(
            f"{action} needs control, and {who} holds it: take control first "
            "(POST /api/teach/control) once it is free; the others watch"
        )
