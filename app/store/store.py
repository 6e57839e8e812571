"""The studio's store: one crash-safe SQLite file under a data folder.

Durability choices:

* **WAL journal** (write-ahead log): readers never block the writer, and a
  transaction is either wholly in the file or wholly absent after a crash.
* **``synchronous=FULL``** by default: the WAL is fsynced at every commit,
  so a committed chunk survives power loss and an OS crash, not only a
  killed process (``NORMAL`` would already survive a killed process, but may
  drop the last commits on power loss). Our commits are few and small
  (a recording chunk every fraction of a second, run progress, events), so
  the fsync costs milliseconds that nobody notices, while a lost
  demonstration is a person's lost work.
* **One transaction per write method**, and **recovery at open**: an
  unfinished recording becomes an incomplete demonstration assembled from
  its chunks, a model still ``learning`` becomes ``interrupted``, a queued or
  running run becomes ``interrupted`` with an event saying so.
* **One writer process**: a lock file beside the database stops a second
  studio from opening (and "recovering") a store that is in use.
"""

from __future__ import annotations

import errno
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from app.store import _schema
from app.store._db import Database
from app.store._rows import now
from app.store.demonstrations import Demonstrations, recover_recordings
from app.store.errors import StoreBusy, StoreCorrupt, StoreReadOnly, StoreUnavailable
from app.store.models import Models, interrupt_learning
from app.store.runs import Runs, interrupt_runs
from app.store.sessions import Sessions
from app.store.sweeps import Sweeps, interrupt_sweeps
from app.store.tasks import Tasks

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock file, one studio per folder by convention
    fcntl = None  # type: ignore[assignment]

#: The database file inside the data folder.
DB_NAME = "studio.sqlite3"
LOCK_NAME = "studio.lock"


@dataclass(frozen=True)
class Recovery:
    """What :meth:`Store.recover` marked (ids, oldest first).

    Attributes:
        demonstrations: unfinished recordings kept as ``incomplete``
            demonstrations assembled from their chunks.
        discarded: unfinished recordings dropped because fewer than 2 samples
            had been written.
        models: models that were ``learning``, now ``interrupted``.
        runs: runs that were queued or running, now ``interrupted`` (each with
            an ``interrupted`` event).
        sweeps: sweeps that were queued or running, now ``interrupted`` (their
            finished cases kept).
    """

    demonstrations: tuple[int, ...] = ()
    discarded: tuple[int, ...] = ()
    models: tuple[int, ...] = ()
    runs: tuple[int, ...] = ()
    sweeps: tuple[int, ...] = ()

    def __bool__(self) -> bool:
        return any((self.demonstrations, self.discarded, self.models, self.runs, self.sweeps))

    def as_dict(self) -> dict[str, list[int]]:
        return {k: list(v) for k, v in asdict(self).items()}


def _prepare_folder(data_dir: Path, read_only: bool) -> None:
    if data_dir.exists() and not data_dir.is_dir():
        raise StoreUnavailable(f"the data folder {data_dir} exists but is not a folder")
    if read_only:
        if not (data_dir / DB_NAME).is_file():
            raise StoreUnavailable(f"there is no store at {data_dir / DB_NAME} to open read-only")
        return
    try:
        data_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        cls = (
            StoreReadOnly
            if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS)
            else StoreUnavailable
        )
        raise cls(f"cannot create the data folder {data_dir}: {exc.strerror or exc}") from exc
    if not os.access(data_dir, os.W_OK | os.X_OK):
        raise StoreReadOnly(
            f"the data folder {data_dir} is not writable; choose another --data folder"
        )
    db = data_dir / DB_NAME
    if db.exists() and not db.is_file():
        raise StoreUnavailable(f"the store {db} exists but is not a file")
    if db.exists() and not os.access(db, os.W_OK):
        raise StoreReadOnly(
            f"the store {db} is read-only; make it writable or choose another --data folder"
        )


def _lock(data_dir: Path) -> IO[str] | None:
    """Hold an exclusive lock on the folder's lock file, or raise :class:`StoreBusy`."""
    if fcntl is None:
        return None
    path = data_dir / LOCK_NAME
    try:
        handle = open(path, "a+", encoding="utf-8")  # noqa: SIM115 - held open for the store's life
    except OSError as exc:
        raise StoreReadOnly(f"cannot create the lock file {path}: {exc.strerror or exc}") from exc
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise StoreBusy(
            f"the store in {data_dir} is already open (process {holder}); stop that studio "
            "or choose another --data folder"
        ) from exc
    handle.seek(0)
    handle.truncate()
    handle.write(str(os.getpid()))
    handle.flush()
    return handle


class Store:
    """The studio's persistent state. Thread-safe: share one instance between threads.

    Open with :meth:`Store.open`; use the tables through :attr:`sessions`,
    :attr:`demonstrations`, :attr:`models`, :attr:`runs`, :attr:`sweeps` and
    :attr:`tasks` (user-defined assembly tasks); close with
    :meth:`close` (or use it as a context manager). Every error is a
    :class:`~app.store.errors.StoreError`.
    """

    def __init__(self, data_dir: Path, db: Database, lock: IO[str] | None) -> None:
        self.data_dir = data_dir
        self.path = db.path
        self._db = db
        self._lock = lock
        self.sessions = Sessions(db)
        self.demonstrations = Demonstrations(db)
        self.models = Models(db)
        self.runs = Runs(db)
        self.sweeps = Sweeps(db)
        self.tasks = Tasks(db)
        #: What the recovery at open marked (empty when read-only or nothing was left over).
        self.recovery = Recovery()

    @classmethod
    def open(
        cls,
        data_dir: str | os.PathLike[str],
        *,
        read_only: bool = False,
        synchronous: str = "FULL",
        max_bytes: int | None = None,
        recover: bool = True,
    ) -> Store:
        """Open (creating if needed) the store in ``data_dir``; migrate and recover it.

        Args:
            data_dir: the data folder (see :func:`app.settings.resolve_data_dir`);
                created if missing.
            read_only: open an existing store without writing anything (no
                lock, no migration, no recovery); writes raise :class:`StoreReadOnly`.
            synchronous: ``"FULL"`` (default, survives power loss) or ``"NORMAL"``.
            max_bytes: optional cap on the database size; writes past it raise
                :class:`StoreFull` and are rolled back.
            recover: run :meth:`recover` as part of opening (default).

        Raises:
            StoreUnavailable: (or a subclass) the folder or file cannot be
                created, written or read, the store is in use by another
                process, or its schema is newer than this code.
        """
        folder = Path(data_dir).expanduser().absolute()
        db = Database(
            folder / DB_NAME, read_only=read_only, synchronous=synchronous, max_bytes=max_bytes
        )
        _prepare_folder(folder, read_only)
        lock = None if read_only else _lock(folder)
        store = cls(folder, db, lock)
        try:
            store._start(recover=recover)
        except BaseException:
            store.close()
            raise
        return store

    def _start(self, *, recover: bool) -> None:
        if self._db.read_only:
            with self._db.read() as conn:
                found = _schema.version(conn)
            if found != _schema.SCHEMA_VERSION:
                raise StoreCorrupt(
                    f"the store {self.path} has schema version {found}, this code needs "
                    f"{_schema.SCHEMA_VERSION}; open it once writable to migrate it"
                )
            return
        with self._db.write() as conn:
            _schema.migrate(conn, str(self.path))
            # Also the write probe: a store that cannot take writes fails here, at start-up.
            conn.execute(
                "INSERT INTO store_info (key, value) VALUES ('created', ?) ON CONFLICT DO NOTHING",
                (repr(now()),),
            )
            conn.execute(
                "INSERT INTO store_info (key, value) VALUES ('last_opened', ?)"
                " ON CONFLICT (key) DO UPDATE SET value = excluded.value",
                (repr(now()),),
            )
            if recover:
                self.recovery = _recover(conn)

    # -- whole-store operations ---------------------------------------------------

    @property
    def schema_version(self) -> int:
        with self._db.read() as conn:
            return _schema.version(conn)

    @property
    def read_only(self) -> bool:
        return self._db.read_only

    def recover(self) -> Recovery:
        """Mark what a crash left unfinished (see :class:`Recovery`), in one transaction.

        Run at open; call it again only when no recording, learning or run is
        in progress in this process, since it would mark those too.
        """
        with self._db.write() as conn:
            return _recover(conn)

    def counts(self) -> dict[str, int]:
        """The number of rows in every table, from one snapshot."""
        with self._db.read() as conn:
            return {
                t: int(conn.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0])
                for t in _schema.TABLES
            }

    def close(self) -> None:
        """Close every connection and release the folder's lock. Idempotent."""
        self._db.close()
        if self._lock is not None:
            self._lock.close()  # closing the file releases the flock
            self._lock = None

    @property
    def closed(self) -> bool:
        return self._db.closed

    def __enter__(self) -> Store:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else ("read-only" if self.read_only else "open")
        return f"Store({str(self.path)!r}, {state})"


def _recover(conn: Any) -> Recovery:
    kept, discarded = recover_recordings(conn)
    return Recovery(
        demonstrations=tuple(kept),
        discarded=tuple(discarded),
        models=tuple(interrupt_learning(conn)),
        runs=tuple(interrupt_runs(conn)),
        sweeps=tuple(interrupt_sweeps(conn)),
    )
