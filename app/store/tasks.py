"""User-defined assembly tasks: a name and its specification (the mapping that
:meth:`sim.Task.from_dict` reads), kept as strict JSON. The store does not validate
a specification; :mod:`app.services.tasks` does before adding it."""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from typing import Any

from app.store._codec import decode_json, encode_dict
from app.store._db import Database
from app.store._rows import check_name, now
from app.store.errors import AlreadyExists, NotFound


def _info(row: sqlite3.Row) -> dict[str, Any]:
    return {"name": row["name"], "spec": decode_json(row["spec"]), "created": row["created"]}


class Tasks:
    """The ``tasks`` table. Info dicts have ``name``, ``spec`` (a dict) and ``created``
    [Unix s]."""

    def __init__(self, db: Database) -> None:
        self._db = db

    def add(self, name: str, spec: Mapping[str, Any]) -> None:
        """Keep task ``name``; :class:`AlreadyExists` when a stored task has that name."""
        name = check_name(name, "a task name")
        text = encode_dict(spec, "a task specification")
        with self._db.write() as conn:
            try:
                conn.execute(
                    "INSERT INTO tasks (name, spec, created) VALUES (?, ?, ?)", (name, text, now())
                )
            except sqlite3.IntegrityError as exc:
                raise AlreadyExists(f"a task called {name!r} already exists") from exc

    def get(self, name: str) -> dict[str, Any]:
        with self._db.read() as conn:
            row = conn.execute("SELECT * FROM tasks WHERE name = ?", (name,)).fetchone()
        if row is None:
            raise NotFound("task", name)
        return _info(row)

    def list(self) -> list[dict[str, Any]]:
        """Every stored task, oldest first."""
        with self._db.read() as conn:
            rows = conn.execute("SELECT * FROM tasks ORDER BY created, name").fetchall()
        return [_info(r) for r in rows]
