"""Who drives the studio from the browser: one seat holds control, the rest watch.

The lease itself is the studio's (:class:`~app.services.lease.TeachLease`, shared
with the studio page's gamepad, SpaceMouse and keyboard); this is the viewer's view
of it, by viser client id. The holder's panel is enabled and its gizmo is the haptic
device; every other client sees the panel disabled and a label naming the holder,
and its gizmo drags are ignored (snapped back). Control is taken only when free (a
holder gives it back with *Release control*, or by closing the page); the first
browser to connect gets it while nobody has it, so one person alone never has to
ask for it. The studio page's embedded view sits in the page's seat (it connects on
``/embed/<seat>``), so the page's devices drive while its view holds control.
"""

from __future__ import annotations

from app.services.lease import TeachLease

__all__ = ["ControlLock", "viewer_name"]


def viewer_name(client_id: int) -> str:
    """How a client is named in the panels ("viewer #3")."""
    return f"viewer #{client_id}"


class ControlLock:
    """The viewer clients' side of the control lease (thread-safe).

    Args:
        lease: the studio's lease (a private one when None, for a viewer alone).
    """

    def __init__(self, lease: TeachLease | None = None) -> None:
        self.lease = lease or TeachLease()
        self._seats: dict[int, str] = {}

    @property
    def version(self) -> int:
        return self.lease.version

    @property
    def holder(self) -> str | None:
        """The holder's name ("viewer #3", "page 1a2b"), or None when control is free."""
        return self.lease.holder

    def seat(self, client_id: int, seat: str | None = None) -> str:
        """The seat of ``client_id``; ``seat`` (the embedding page's) binds it."""
        if seat is not None:
            self._seats[client_id] = seat
        return self._seats.get(client_id, f"viewer:{client_id}")

    def has(self, client_id: int | None) -> bool:
        """Whether ``client_id`` holds control (None never does)."""
        return client_id is not None and self.lease.has(self.seat(client_id))

    def take(self, client_id: int) -> bool:
        """Give control to ``client_id`` when it is free (or already its seat's)."""
        return self.lease.take(self.seat(client_id), viewer_name(client_id))

    def release(self, client_id: int) -> bool:
        """Free control if ``client_id``'s seat holds it; returns whether it did."""
        return self.lease.release(self.seat(client_id))

    def forget(self, client_id: int) -> None:
        """``client_id`` disconnected: release its seat's control and forget the seat."""
        self.release(client_id)
        self._seats.pop(client_id, None)

    def label(self, client_id: int) -> str:
        """The control line of ``client_id``'s panel (markdown)."""
        holder = self.holder
        if holder is None:
            return "**Control:** free · press *Take control* to drive the cell"
        if self.has(client_id):
            return f"**Control:** you ({viewer_name(client_id)}) · others watch"
        return f"**Control:** {holder} · you ({viewer_name(client_id)}) watch"
