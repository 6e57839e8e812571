"""Small helpers shared by the store's tables: clocks, names, id look-ups, blob reads."""

from __future__ import annotations

import sqlite3
import time
import unicodedata

import numpy as np

from app.store._codec import decode_array
from app.store.errors import InvalidRecord, NotFound

MAX_NAME = 100
#: SQLite's INTEGER range: a row id outside it cannot exist (and cannot be bound).
_ID_RANGE = (-(2**63), 2**63 - 1)


def now() -> float:
    """Wall-clock time as Unix seconds [s]."""
    return time.time()


def check_name(value: object, what: str) -> str:
    """A display name: a non-empty string of at most :data:`MAX_NAME` printable characters."""
    if not isinstance(value, str):
        raise InvalidRecord(f"{what} must be a string, got {type(value).__name__}")
    name = value.strip()
    if not name or len(name) > MAX_NAME:
        raise InvalidRecord(f"{what} must have 1 to {MAX_NAME} characters, got {len(name)}")
    if any(unicodedata.category(c).startswith("C") for c in name):
        raise InvalidRecord(f"{what} must not contain control characters: {value!r}")
    return name


def check_kind(value: object, what: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise InvalidRecord(f"{what} must be one of {list(allowed)}, got {value!r}")
    return str(value)


def require(conn: sqlite3.Connection, table: str, kind: str, row_id: object) -> sqlite3.Row:
    """The row ``row_id`` of ``table``, or :class:`NotFound` naming ``kind`` and the id
    (also for an id beyond SQLite's 64-bit range, which no row can have)."""
    if isinstance(row_id, bool) or not isinstance(row_id, int):
        raise NotFound(kind, row_id)
    if not _ID_RANGE[0] <= row_id <= _ID_RANGE[1]:
        raise NotFound(kind, row_id)
    row = conn.execute(f"SELECT * FROM {table} WHERE id = ?", (row_id,)).fetchone()
    if row is None:
        raise NotFound(kind, row_id)
    return row


#: The statuses of a run or sweep that is still to finish.
ACTIVE = ("queued", "running")


def require_active(
    conn: sqlite3.Connection, table: str, kind: str, row_id: int, action: str
) -> sqlite3.Row:
    """The row ``row_id`` of ``table`` (a run or a sweep), which must be queued or running
    to ``action``; :class:`InvalidRecord` says its status otherwise."""
    row = require(conn, table, kind, row_id)
    if row["status"] not in ACTIVE:
        raise InvalidRecord(
            f"{kind} {row_id} is already {row['status']}; only a queued or running {kind} "
            f"can {action}"
        )
    return row


def insert_queued(conn: sqlite3.Connection, table: str, values: dict[str, object]) -> int:
    """Insert a ``queued`` row of ``table`` (runs, sweeps) from ``values`` (its columns,
    ``session_id`` and ``model_id`` among them: the session and a given model must
    exist); returns its id."""
    require(conn, "sessions", "session", values["session_id"])
    if values.get("model_id") is not None:
        require(conn, "models", "model", values["model_id"])
    columns = ", ".join([*values, "status", "created"])
    marks = ", ".join("?" * len(values))
    cur = conn.execute(
        f"INSERT INTO {table} ({columns}) VALUES ({marks}, 'queued', ?)", (*values.values(), now())
    )
    assert cur.lastrowid is not None
    return int(cur.lastrowid)


def set_running(conn: sqlite3.Connection, table: str, kind: str, row_id: int) -> None:
    """``queued`` -> ``running`` (a no-op on one already running; its start time kept)."""
    require_active(conn, table, kind, row_id, "start")
    conn.execute(
        f"UPDATE {table} SET status = 'running', started = COALESCE(started, ?) WHERE id = ?",
        (now(), row_id),
    )


def read_blobs(
    conn: sqlite3.Connection, table: str, key: str, row_id: int
) -> dict[str, np.ndarray]:
    """Every ``(name, data)`` blob of ``table`` whose ``key`` column is ``row_id``, decoded."""
    rows = conn.execute(
        f"SELECT name, data FROM {table} WHERE {key} = ? ORDER BY rowid", (row_id,)
    ).fetchall()
    return {name: decode_array(name, data) for name, data in rows}


def write_blobs(
    conn: sqlite3.Connection, table: str, key: str, row_id: int, blobs: list[tuple[str, bytes]]
) -> None:
    conn.executemany(
        f"INSERT INTO {table} ({key}, name, data) VALUES (?, ?, ?)",
        [(row_id, name, data) for name, data in blobs],
    )


def select(
    conn: sqlite3.Connection, table: str, session_id: int | None, **equal: object
) -> list[sqlite3.Row]:
    """Rows of ``table``, oldest first, of one session (if given) with columns equal to
    the given values (``None`` values are no filter)."""
    where, args = [], []
    if session_id is not None:
        require(conn, "sessions", "session", session_id)
        where.append("session_id = ?")
        args.append(session_id)
    for column, value in equal.items():
        if value is not None:
            where.append(f"{column} = ?")
            args.append(value)
    clause = f" WHERE {' AND '.join(where)}" if where else ""
    return conn.execute(f"SELECT * FROM {table}{clause} ORDER BY id", args).fetchall()
