"""Runs: background executions and experiments, their progress, outcome, traces and events.

Status goes ``queued`` -> ``running`` -> one of :data:`FINAL` (``finish``);
``interrupted`` is set only by recovery, for a run that was queued or
running when the process died. Events are appended at any time (state
changes, classifications, the safety stop) and read back in order.
"""

from __future__ import annotations

import math
import sqlite3
from collections.abc import Mapping
from typing import Any

import numpy as np

from app.store._codec import decode_json, encode_arrays, encode_dict, encode_json
from app.store._db import Database
from app.store._rows import (
    ACTIVE,
    check_kind,
    insert_queued,
    now,
    read_blobs,
    require,
    require_active,
    select,
    set_running,
    write_blobs,
)
from app.store.errors import InvalidRecord

KINDS = ("run", "experiment")
STATUSES = ("queued", "running", "succeeded", "failed", "stopped", "interrupted")
#: The statuses :meth:`Runs.finish` accepts.
FINAL = ("succeeded", "failed", "stopped")
MAX_EVENT_KIND = 64


def _info(conn: sqlite3.Connection, row: sqlite3.Row) -> dict[str, Any]:
    traces = conn.execute(
        "SELECT name FROM run_traces WHERE run_id = ? ORDER BY rowid", (row["id"],)
    )
    events = conn.execute("SELECT COUNT(*) FROM events WHERE run_id = ?", (row["id"],)).fetchone()
    return {
        "id": row["id"],
        "session_id": row["session_id"],
        "model_id": row["model_id"],
        "kind": row["kind"],
        "params": decode_json(row["params"]),
        "status": row["status"],
        "active": row["status"] in ACTIVE,
        "progress": row["progress"],
        "outcome": decode_json(row["outcome"]),
        "created": row["created"],
        "started": row["started"],
        "finished": row["finished"],
        "traces": [r[0] for r in traces],
        "events": int(events[0]),
    }


def _event(row: sqlite3.Row) -> dict[str, Any]:
    return {**dict(row), "data": decode_json(row["data"])}


def _active(conn: sqlite3.Connection, run_id: int, action: str) -> sqlite3.Row:
    return require_active(conn, "runs", "run", run_id, action)


def _insert_event(
    conn: sqlite3.Connection, run_id: int, t: float, kind: str, *, reason: str, data: str | None
) -> int:
    cur = conn.execute(
        "INSERT INTO events (run_id, t, kind, reason, data, created) VALUES (?, ?, ?, ?, ?, ?)",
        (run_id, t, kind, reason, data, now()),
    )
    assert cur.lastrowid is not None
    return int(cur.lastrowid)


class Runs:
    """The ``runs`` table with its traces and events.

    Info dicts have ``id``, ``session_id``, ``model_id`` (or None), ``kind``
    (one of :data:`KINDS`), ``params``, ``status`` (one of :data:`STATUSES`),
    ``active``, ``progress`` (0 to 1), ``outcome`` (None until finished),
    ``created`` / ``started`` / ``finished`` [Unix s], ``traces`` (the stored
    trace names) and ``events`` (how many). Event dicts have ``id``,
    ``run_id``, ``t`` (run time [s]), ``kind``, ``reason``, ``data``, ``created``.
    """

    def __init__(self, db: Database) -> None:
        self._db = db

    def create(
        self,
        session_id: int,
        *,
        kind: str = "run",
        model_id: int | None = None,
        params: Mapping[str, Any] | None = None,
    ) -> int:
        """A ``queued`` run; the session and the model (if given) must exist. Returns its id."""
        kind = check_kind(kind, "a run kind", KINDS)
        params_json = encode_dict(params, "run parameters")
        values = {"session_id": session_id, "model_id": model_id, "kind": kind}
        with self._db.write() as conn:
            return insert_queued(conn, "runs", {**values, "params": params_json})

    def mark_running(self, run_id: int) -> None:
        """``queued`` -> ``running`` (a no-op on a run already running)."""
        with self._db.write() as conn:
            set_running(conn, "runs", "run", run_id)

    def update_progress(self, run_id: int, progress: float) -> None:
        """Set the progress (0 to 1) of an active run; a queued run becomes ``running``."""
        if (
            isinstance(progress, bool)
            or not isinstance(progress, int | float)
            or not (math.isfinite(progress) and 0.0 <= progress <= 1.0)
        ):
            raise InvalidRecord(f"progress must be a number from 0 to 1, got {progress!r}")
        with self._db.write() as conn:
            _active(conn, run_id, "make progress")
            conn.execute(
                "UPDATE runs SET status = 'running', started = COALESCE(started, ?), progress = ?"
                " WHERE id = ?",
                (now(), float(progress), run_id),
            )

    def finish(
        self,
        run_id: int,
        status: str,
        *,
        outcome: Mapping[str, Any] | None = None,
        traces: Mapping[str, Any] | None = None,
    ) -> None:
        """End an active run with its outcome and traces, in one transaction.

        Args:
            status: one of :data:`FINAL`.
            outcome: JSON-serialisable result (success, errors, Table 1 row...).
            traces: named arrays (commanded and actual trajectory, forces...).
        """
        status = check_kind(status, "a final run status", FINAL)
        outcome_json = encode_dict(outcome, "the run outcome")
        blobs = encode_arrays(traces or {}, "run traces")
        with self._db.write() as conn:
            _active(conn, run_id, "finish")
            write_blobs(conn, "run_traces", "run_id", run_id, blobs)
            conn.execute(
                "UPDATE runs SET status = ?, outcome = ?, finished = ?,"
                " progress = CASE WHEN ? = 'succeeded' THEN 1.0 ELSE progress END WHERE id = ?",
                (status, outcome_json, now(), status, run_id),
            )

    def get(self, run_id: int) -> dict[str, Any]:
        with self._db.read() as conn:
            return _info(conn, require(conn, "runs", "run", run_id))

    def list(
        self, session_id: int | None = None, *, kind: str | None = None, status: str | None = None
    ) -> list[dict[str, Any]]:
        """Info dicts, oldest first, optionally filtered by session, kind and status."""
        kind = None if kind is None else check_kind(kind, "a run kind", KINDS)
        status = None if status is None else check_kind(status, "a run status", STATUSES)
        with self._db.read() as conn:
            rows = select(conn, "runs", session_id, kind=kind, status=status)
            return [_info(conn, r) for r in rows]

    def traces(self, run_id: int) -> dict[str, np.ndarray]:
        """The named trace arrays of a run (empty until it finished)."""
        with self._db.read() as conn:
            require(conn, "runs", "run", run_id)
            return read_blobs(conn, "run_traces", "run_id", run_id)

    def add_event(
        self,
        run_id: int,
        t: float,
        kind: str,
        *,
        reason: str = "",
        data: Mapping[str, Any] | None = None,
    ) -> int:
        """Append an event at run time ``t`` [s]; returns its id (ids increase in order)."""
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
            raise InvalidRecord(f"event time t must be a finite number of seconds, got {t!r}")
        if not isinstance(kind, str) or not 0 < len(kind) <= MAX_EVENT_KIND:
            raise InvalidRecord(f"event kind must be a string of 1 to {MAX_EVENT_KIND} characters")
        data_json = None if data is None else encode_dict(data, "event data")
        with self._db.write() as conn:
            require(conn, "runs", "run", run_id)
            return _insert_event(conn, run_id, float(t), kind, reason=str(reason), data=data_json)

    def events(
        self, run_id: int, *, after_id: int = 0, limit: int | None = None
    ) -> list[dict[str, Any]]:
        """Events of a run in order: those with id > ``after_id`` (polling), at most ``limit``."""
        with self._db.read() as conn:
            require(conn, "runs", "run", run_id)
            rows = conn.execute(
                "SELECT * FROM events WHERE run_id = ? AND id > ? ORDER BY id LIMIT ?",
                (run_id, after_id, -1 if limit is None else max(0, int(limit))),
            )
            return [_event(r) for r in rows.fetchall()]


def interrupt_runs(conn: sqlite3.Connection) -> list[int]:
    """Mark every queued or running run ``interrupted`` with an event (inside a write)."""
    rows = conn.execute("SELECT id, status FROM runs WHERE status IN ('queued', 'running')")
    ids = []
    for run_id, status in rows.fetchall():
        last = conn.execute("SELECT MAX(t) FROM events WHERE run_id = ?", (run_id,)).fetchone()[0]
        reason = (
            f"the studio stopped while the run was {status}; marked interrupted at the next start"
        )
        data = encode_json({"previous_status": status}, "event data")
        _insert_event(conn, run_id, float(last or 0.0), "interrupted", reason=reason, data=data)
        conn.execute(
            "UPDATE runs SET status = 'interrupted', finished = ? WHERE id = ?", (now(), run_id)
        )
        ids.append(int(run_id))
    return ids
