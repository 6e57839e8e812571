"""Sweeps: a design run over a model, and one row per finished case.

Status goes ``queued`` -> ``running`` -> one of :data:`FINAL`; recovery marks
a queued or running sweep ``interrupted`` (every finished case stays: each
row is its own transaction), and :meth:`Sweeps.reopen` queues a stopped,
failed or interrupted sweep again so that only its missing cases run.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from typing import Any

from app.store._codec import decode_json, encode_dict, encode_json
from app.store._db import Database
from app.store._rows import (
    ACTIVE,
    check_kind,
    insert_queued,
    now,
    require,
    require_active,
    select,
    set_running,
)
from app.store.errors import InvalidRecord

STATUSES = ("queued", "running", "succeeded", "failed", "stopped", "interrupted")
FINAL = ("succeeded", "failed", "stopped")
#: Statuses from which a sweep may resume.
RESUMABLE = ("failed", "stopped", "interrupted")
MAX_BACKEND = 32


def _info(conn: sqlite3.Connection, row: sqlite3.Row) -> dict[str, Any]:
    outcomes = dict(
        conn.execute(
            "SELECT outcome, COUNT(*) FROM sweep_cases WHERE sweep_id = ? GROUP BY outcome",
            (row["id"],),
        ).fetchall()
    )
    done = int(sum(outcomes.values()))
    return {
        "id": row["id"],
        "session_id": row["session_id"],
        "model_id": row["model_id"],
        "design": decode_json(row["design"]),
        "backend": row["backend"],
        "cases": row["cases"],
        "done": done,
        "outcomes": outcomes,
        "progress": done / row["cases"],
        "status": row["status"],
        "active": row["status"] in ACTIVE,
        "error": row["error"],
        "created": row["created"],
        "started": row["started"],
        "finished": row["finished"],
    }


def _active(conn: sqlite3.Connection, sweep_id: int, action: str) -> sqlite3.Row:
    return require_active(conn, "sweeps", "sweep", sweep_id, action)


class Sweeps:
    """The ``sweeps`` table and its case rows.

    Info dicts have ``id``, ``session_id``, ``model_id``, ``design`` (as given),
    ``backend``, ``cases`` (how many the design has), ``done`` (rows stored),
    ``outcomes`` (rows per outcome), ``progress`` (done / cases), ``status``,
    ``active``, ``error``, ``created`` / ``started`` / ``finished`` [Unix s].
    """

    def __init__(self, db: Database) -> None:
        self._db = db

    def create(
        self,
        session_id: int,
        *,
        model_id: int | None,
        design: Mapping[str, Any],
        backend: str,
        cases: int,
    ) -> int:
        """A ``queued`` sweep of ``cases`` cases; returns its id."""
        if not isinstance(backend, str) or not 0 < len(backend) <= MAX_BACKEND:
            raise InvalidRecord(f"backend must be a name of 1 to {MAX_BACKEND} characters")
        if isinstance(cases, bool) or not isinstance(cases, int) or cases < 1:
            raise InvalidRecord(f"a sweep needs at least one case, got {cases!r}")
        design_json = encode_dict(design, "the sweep design")
        values = {"session_id": session_id, "model_id": model_id, "design": design_json}
        with self._db.write() as conn:
            return insert_queued(conn, "sweeps", {**values, "backend": backend, "cases": cases})

    def mark_running(self, sweep_id: int) -> None:
        """``queued`` -> ``running`` (a no-op on a sweep already running)."""
        with self._db.write() as conn:
            set_running(conn, "sweeps", "sweep", sweep_id)

    def add_row(self, sweep_id: int, row: Mapping[str, Any]) -> None:
        """Store one finished case (``row["index"]``, ``row["outcome"]``); a case stored
        again replaces its row."""
        idx, outcome = row.get("index"), row.get("outcome")
        if isinstance(idx, bool) or not isinstance(idx, int) or idx < 0:
            raise InvalidRecord(f"a case row needs a case index >= 0, got {idx!r}")
        if not isinstance(outcome, str) or not outcome:
            raise InvalidRecord(f"a case row needs an outcome, got {outcome!r}")
        text = encode_json(dict(row), "a sweep case row")
        with self._db.write() as conn:
            sweep = _active(conn, sweep_id, "take rows")
            if idx >= sweep["cases"]:
                raise InvalidRecord(f"case {idx} is beyond sweep {sweep_id}'s {sweep['cases']}")
            conn.execute(
                "INSERT OR REPLACE INTO sweep_cases (sweep_id, idx, outcome, row, created)"
                " VALUES (?, ?, ?, ?, ?)",
                (sweep_id, idx, outcome, text, now()),
            )

    def finish(self, sweep_id: int, status: str, *, error: str | None = None) -> None:
        status = check_kind(status, "a final sweep status", FINAL)
        with self._db.write() as conn:
            _active(conn, sweep_id, "finish")
            conn.execute(
                "UPDATE sweeps SET status = ?, error = ?, finished = ? WHERE id = ?",
                (status, error, now(), sweep_id),
            )

    def reopen(self, sweep_id: int) -> None:
        """A stopped, failed or interrupted sweep back to ``queued`` (for a resume)."""
        with self._db.write() as conn:
            row = require(conn, "sweeps", "sweep", sweep_id)
            if row["status"] not in RESUMABLE:
                raise InvalidRecord(
                    f"sweep {sweep_id} is {row['status']}; only a sweep that is "
                    f"{', '.join(RESUMABLE)} can resume"
                )
            conn.execute(
                "UPDATE sweeps SET status = 'queued', error = NULL, finished = NULL WHERE id = ?",
                (sweep_id,),
            )

    def get(self, sweep_id: int) -> dict[str, Any]:
        with self._db.read() as conn:
            return _info(conn, require(conn, "sweeps", "sweep", sweep_id))

    def list(self, session_id: int | None = None) -> list[dict[str, Any]]:
        """Info dicts, oldest first, optionally of one session."""
        with self._db.read() as conn:
            return [_info(conn, r) for r in select(conn, "sweeps", session_id)]

    def rows(self, sweep_id: int) -> list[dict[str, Any]]:
        """The stored rows, by case index."""
        with self._db.read() as conn:
            require(conn, "sweeps", "sweep", sweep_id)
            cur = conn.execute(
                "SELECT row FROM sweep_cases WHERE sweep_id = ? ORDER BY idx", (sweep_id,)
            )
            return [decode_json(r[0]) for r in cur.fetchall()]

    def done_indices(self, sweep_id: int) -> set[int]:
        with self._db.read() as conn:
            require(conn, "sweeps", "sweep", sweep_id)
            cur = conn.execute("SELECT idx FROM sweep_cases WHERE sweep_id = ?", (sweep_id,))
            return {int(r[0]) for r in cur.fetchall()}


def interrupt_sweeps(conn: sqlite3.Connection) -> list[int]:
    """Mark every queued or running sweep ``interrupted`` (inside a write)."""
    ids = [
        int(r[0])
        for r in conn.execute("SELECT id FROM sweeps WHERE status IN ('queued', 'running')")
    ]
    for sweep_id in ids:
        conn.execute(
            "UPDATE sweeps SET status = 'interrupted', finished = ?, error = ? WHERE id = ?",
            (now(), "the studio stopped during the sweep; resume runs the missing cases", sweep_id),
        )
    return ids
