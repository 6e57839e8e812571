"""SQLite plumbing: one connection per thread, serialised write transactions, error mapping.

Every thread that touches the store gets its own connection (WAL lets those
readers run while a write is in progress and never block it). Writes take a
process-wide lock and then ``BEGIN IMMEDIATE``, so in-process writers queue
on the lock instead of polling SQLite's busy handler, and a transaction
never has to upgrade a read snapshot to a write one (which could fail with
``SQLITE_BUSY`` halfway). Other processes are waited for up to the busy
timeout. Connections of threads that have ended are closed the next time a
new thread connects, and all of them on :meth:`Database.close`.

Every :class:`sqlite3.Error` leaves this module as a :class:`StoreError`
subclass whose message names the database file.
"""

from __future__ import annotations

import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from app.store.errors import (
    InvalidRecord,
    StoreBusy,
    StoreCorrupt,
    StoreError,
    StoreFull,
    StoreReadOnly,
    StoreUnavailable,
)

SYNCHRONOUS_MODES = ("FULL", "NORMAL")
_WAL_SIZE_LIMIT = 64 * 1024 * 1024  # truncate the WAL back to this after a checkpoint [bytes]


def translate(exc: sqlite3.Error, path: Path) -> StoreError:
    """The :class:`StoreError` that explains an SQLite error on the file ``path``."""
    name = getattr(exc, "sqlite_errorname", "") or ""
    if name.startswith("SQLITE_FULL"):
        return StoreFull(
            f"the store {path} is full (no disk space left, or its size cap reached); "
            f"the write was rolled back and nothing was stored: {exc}"
        )
    if name.startswith("SQLITE_READONLY") or "readonly database" in str(exc):
        return StoreReadOnly(
            f"the store {path} is read-only (opened read-only, or its file or folder is not "
            f"writable); nothing was written: {exc}"
        )
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")):
        return StoreBusy(f"the store {path} is locked by another process: {exc}")
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")):
        return StoreCorrupt(f"the store {path} is not a readable LfD Studio database: {exc}")
    if name.startswith(("SQLITE_CANTOPEN", "SQLITE_IOERR", "SQLITE_PERM", "SQLITE_AUTH")):
        return StoreUnavailable(f"cannot use the store {path}: {exc}")
    if isinstance(exc, sqlite3.IntegrityError):
        return InvalidRecord(f"the store {path} refused the write: {exc}")
    if isinstance(exc, sqlite3.ProgrammingError):
        return StoreError(f"the store {path} is closed or misused: {exc}")
    return StoreError(f"the store {path} failed: {exc}")


class Database:
    """The connections to one SQLite file.

    Args:
        path: the database file.
        read_only: open with ``mode=ro`` and ``query_only``; writes raise
            :class:`StoreReadOnly`.
        synchronous: ``"FULL"`` (fsync the WAL at every commit: a commit
            survives power loss) or ``"NORMAL"`` (survives a crash of the
            process, may lose the last commits on power loss).
        max_bytes: optional cap on the file size; a write past it raises
            :class:`StoreFull` and is rolled back.
        busy_timeout_s: how long to wait for another process's write lock [s].
    """

    def __init__(
        self,
        path: Path,
        *,
        read_only: bool = False,
        synchronous: str = "FULL",
        max_bytes: int | None = None,
        busy_timeout_s: float = 10.0,
    ) -> None:
        if synchronous not in SYNCHRONOUS_MODES:
            raise InvalidRecord(
                f"synchronous must be one of {SYNCHRONOUS_MODES}, got {synchronous!r}"
            )
        if max_bytes is not None and max_bytes <= 0:
            raise InvalidRecord(f"max_bytes must be a positive number of bytes, got {max_bytes}")
        self.path = path
        self.read_only = read_only
        self._synchronous = synchronous
        self._max_bytes = max_bytes
        self._busy_timeout_s = busy_timeout_s
        self._local = threading.local()
        self._registry: dict[int, tuple[threading.Thread, sqlite3.Connection]] = {}
        self._registry_lock = threading.Lock()
        self._write_lock = threading.Lock()
        self._closed = False

    # -- connections ----------------------------------------------------------

    def _connect(self) -> sqlite3.Connection:
        try:
            if self.read_only:
                target, uri = f"{self.path.as_uri()}?mode=ro", True
            else:
                target, uri = str(self.path), False
            conn = sqlite3.connect(
                target,
                uri=uri,
                timeout=self._busy_timeout_s,
                isolation_level=None,  # we issue BEGIN / COMMIT ourselves
                check_same_thread=False,  # close() may close it from another thread
            )
        except sqlite3.Error as exc:
            raise translate(exc, self.path) from exc
        conn.row_factory = sqlite3.Row
        try:
            conn.execute("PRAGMA foreign_keys = ON")
            if self.read_only:
                conn.execute("PRAGMA query_only = ON")
            else:
                mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
                if str(mode).lower() != "wal":
                    raise StoreUnavailable(
                        f"the store {self.path} cannot use write-ahead logging (journal mode "
                        f"stays {mode!r}); put the --data folder on a local file system"
                    )
                conn.execute(f"PRAGMA journal_size_limit = {_WAL_SIZE_LIMIT}")
            conn.execute(f"PRAGMA synchronous = {self._synchronous}")
            if self._max_bytes is not None:
                page = int(conn.execute("PRAGMA page_size").fetchone()[0])
                conn.execute(f"PRAGMA max_page_count = {max(1, self._max_bytes // page)}")
        except sqlite3.Error as exc:
            conn.close()
            raise translate(exc, self.path) from exc
        except BaseException:
            conn.close()
            raise
        return conn

    def conn(self) -> sqlite3.Connection:
        """This thread's connection (created on first use)."""
        if self._closed:
            raise StoreError(f"the store {self.path} is closed")
        conn: sqlite3.Connection | None = getattr(self._local, "conn", None)
        if conn is not None:
            return conn
        conn = self._connect()
        with self._registry_lock:
            if self._closed:
                conn.close()
                raise StoreError(f"the store {self.path} is closed")
            for key in [k for k, (t, _) in self._registry.items() if not t.is_alive()]:
                self._registry.pop(key)[1].close()
            self._registry[id(conn)] = (threading.current_thread(), conn)
        self._local.conn = conn
        return conn

    def close(self) -> None:
        """Close every connection; later calls raise :class:`StoreError`. Idempotent."""
        with self._registry_lock:
            self._closed = True
            entries, self._registry = list(self._registry.values()), {}
        for _, conn in entries:
            with suppress(sqlite3.Error):
                conn.close()

    @property
    def closed(self) -> bool:
        return self._closed

    # -- transactions -----------------------------------------------------------

    @contextmanager
    def write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: everything inside commits together or not at all."""
        conn = self.conn()  # read-only: query_only makes BEGIN IMMEDIATE fail, SQLITE_READONLY
        assert not conn.in_transaction, "store transactions do not nest"
        with self._write_lock:
            try:
                conn.execute("BEGIN IMMEDIATE")
                yield conn
                conn.execute("COMMIT")
            except sqlite3.Error as exc:
                _rollback(conn)
                raise translate(exc, self.path) from exc
            except BaseException:
                _rollback(conn)
                raise

    @contextmanager
    def read(self) -> Iterator[sqlite3.Connection]:
        """One read transaction: a consistent snapshot across several queries."""
        conn = self.conn()
        if conn.in_transaction:  # already inside this thread's write
            yield conn
            return
        try:
            conn.execute("BEGIN")
            yield conn
        except sqlite3.Error as exc:
            _rollback(conn)
            raise translate(exc, self.path) from exc
        finally:
            _rollback(conn)  # a read has nothing to commit


def _rollback(conn: sqlite3.Connection) -> None:
    if conn.in_transaction:
        with suppress(sqlite3.Error):
            conn.execute("ROLLBACK")
