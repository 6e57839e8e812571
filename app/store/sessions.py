"""Sessions: named groups of demonstrations, models and runs (one per teaching session)."""

from __future__ import annotations

import sqlite3
from typing import Any

from app.store._db import Database
from app.store._rows import check_name, now, require
from app.store.errors import AlreadyExists, NotFound

#: The session that the scripted sample demonstrations and a newcomer's first run use.
SAMPLE_SESSION = "sample"
#: The assembly task of a session created without one (and of every session from before
#: sessions had tasks).
DEFAULT_TASK = "rj45"

_SELECT = """
SELECT s.id, s.name, s.task, s.created,
    (SELECT COUNT(*) FROM demonstrations d WHERE d.session_id = s.id) AS demonstrations,
    (SELECT COUNT(*) FROM models m WHERE m.session_id = s.id) AS models,
    (SELECT COUNT(*) FROM runs r WHERE r.session_id = s.id) AS runs
FROM sessions s
"""


def _info(row: sqlite3.Row) -> dict[str, Any]:
    return dict(row)


class Sessions:
    """The ``sessions`` table.

    Info dicts have ``id``, ``name``, ``task`` (the name of its assembly task; the
    caller checks that the task exists), ``created`` [Unix s] and the number of
    ``demonstrations``, ``models`` and ``runs`` in the session.
    """

    def __init__(self, db: Database) -> None:
        self._db = db

    def create(self, name: str, task: str = DEFAULT_TASK) -> int:
        """A new session of assembly task ``task``; returns its id. Raises
        :class:`AlreadyExists` if the name is taken."""
        name = check_name(name, "a session name")
        task = check_name(task, "a task name")
        with self._db.write() as conn:
            return self._insert(conn, name, task)

    def ensure(self, name: str = SAMPLE_SESSION) -> int:
        """The id of the session called ``name``, created if missing (atomic)."""
        name = check_name(name, "a session name")
        with self._db.write() as conn:
            row = conn.execute("SELECT id FROM sessions WHERE name = ?", (name,)).fetchone()
            return int(row["id"]) if row is not None else self._insert(conn, name)

    def get(self, session_id: int) -> dict[str, Any]:
        with self._db.read() as conn:
            require(conn, "sessions", "session", session_id)
            return _info(conn.execute(_SELECT + "WHERE s.id = ?", (session_id,)).fetchone())

    def by_name(self, name: str) -> dict[str, Any]:
        with self._db.read() as conn:
            row = conn.execute(_SELECT + "WHERE s.name = ?", (name,)).fetchone()
        if row is None:
            raise NotFound("session", name)
        return _info(row)

    def list(self) -> list[dict[str, Any]]:
        """Every session, oldest first."""
        with self._db.read() as conn:
            return [_info(r) for r in conn.execute(_SELECT + "ORDER BY s.id").fetchall()]

    @staticmethod
    def _insert(conn: sqlite3.Connection, name: str, task: str = DEFAULT_TASK) -> int:
        try:
            cur = conn.execute(
                "INSERT INTO sessions (name, task, created) VALUES (?, ?, ?)", (name, task, now())
            )
        except sqlite3.IntegrityError as exc:
            raise AlreadyExists(f"a session called {name!r} already exists") from exc
        assert cur.lastrowid is not None
        return int(cur.lastrowid)
