"""The store's exceptions: one base, precise subclasses, each message naming the path or id.

``app`` maps these to HTTP status codes in one handler: :class:`NotFound` is a
404, :class:`AlreadyExists` and :class:`InvalidRecord` are bad requests or
conflicts, every :class:`StoreUnavailable` is a 503 (the store cannot take
writes: read-only, full, busy or unreadable).
"""

from __future__ import annotations


class StoreError(RuntimeError):
    """Base class of every error raised by :mod:`app.store`."""


class NotFound(StoreError, LookupError):
    """No row of that kind has that id (or name); the message names both."""

    def __init__(self, kind: str, key: object) -> None:
        super().__init__(f"{kind} {key!r} not found")
        self.kind = kind
        self.key = key


class AlreadyExists(StoreError):
    """A row with that unique name already exists (session names)."""


class InvalidRecord(StoreError, ValueError):
    """A value cannot be stored as given (bad status, array, JSON or state transition).

    The message says what was wrong and what would have been allowed.
    """


class StoreUnavailable(StoreError):
    """The store cannot be opened or written: the message names the path and the cause."""


class StoreReadOnly(StoreUnavailable):
    """The store's folder or file is read-only (or it was opened read-only)."""


class StoreFull(StoreUnavailable):
    """The disk (or the configured size cap) is full; the write was rolled back."""


class StoreBusy(StoreUnavailable):
    """Another process held the store's write lock for longer than the busy timeout."""


class StoreCorrupt(StoreUnavailable):
    """The file is not an SQLite database, or is damaged, or is from a newer schema."""
