"""Who drives the studio from the browser: one viser client holds control, the rest watch.

The holder's panel is enabled and its gizmo is the haptic device; every other
client sees the panel disabled and a label naming the holder, and its gizmo
drags are ignored (snapped back). Control is taken only when free (a holder
gives it back with *Release control*, or by closing the page); the first
browser to connect gets it while nobody has it, so one person alone never
has to ask for it. REST clients are not affected.
"""

from __future__ import annotations

import threading

__all__ = ["ControlLock", "viewer_name"]


def viewer_name(client_id: int) -> str:
    """How a client is named in the panels ("viewer #3")."""
    return f"viewer #{client_id}"


class ControlLock:
    """The holder's client id, or None when control is free (thread-safe).

    ``version`` increases on every change so views can redraw only then.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._holder: int | None = None
        self.version = 0

    @property
    def holder(self) -> int | None:
        return self._holder

    def has(self, client_id: int | None) -> bool:
        """Whether ``client_id`` holds control (None never does)."""
        return client_id is not None and self._holder == client_id

    def take(self, client_id: int) -> bool:
        """Give control to ``client_id`` when it is free (or already theirs)."""
        with self._lock:
            if self._holder not in (None, client_id):
                return False
            if self._holder is None:
                self._holder = client_id
                self.version += 1
            return True

    def release(self, client_id: int) -> bool:
        """Free control if ``client_id`` holds it; returns whether it did."""
        with self._lock:
            if self._holder != client_id:
                return False
            self._holder = None
            self.version += 1
            return True

    def label(self, client_id: int) -> str:
        """The control line of ``client_id``'s panel (markdown)."""
        holder = self._holder
        if holder is None:
            return "**Control:** free · press *Take control* to drive the cell"
        if holder == client_id:
            return f"**Control:** you ({viewer_name(client_id)}) · others watch"
        return f"**Control:** {viewer_name(holder)} · you ({viewer_name(client_id)}) watch"
