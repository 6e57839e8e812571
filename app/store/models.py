"""Learned models: a ``learning`` row first, then its arrays and metadata once ready.

A model is stored generically: the learner's ``to_arrays()`` as named
``.npy`` blobs plus a JSON metadata dict (quality figures included), the
learning parameters and the ids of the demonstrations it came from. The
model keeps its own arrays, so deleting a demonstration never breaks it.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from app.store._codec import decode_json, encode_arrays, encode_dict, encode_json
from app.store._db import Database
from app.store._rows import check_kind, now, read_blobs, require, select, write_blobs
from app.store.errors import InvalidRecord

STATUSES = ("learning", "ready", "failed", "interrupted")


def _info(row: sqlite3.Row, arrays: list[str]) -> dict[str, Any]:
    return {
        "id": row["id"],
        "session_id": row["session_id"],
        "status": row["status"],
        "demo_ids": decode_json(row["demo_ids"]),
        "params": decode_json(row["params"]),
        "metadata": decode_json(row["metadata"]),
        "error": row["error"],
        "created": row["created"],
        "finished": row["finished"],
        "arrays": arrays,
    }


def _names(conn: sqlite3.Connection, model_id: int) -> list[str]:
    rows = conn.execute(
        "SELECT name FROM model_arrays WHERE model_id = ? ORDER BY rowid", (model_id,)
    )
    return [r[0] for r in rows]


class Models:
    """The ``models`` table with its arrays.

    Info dicts have ``id``, ``session_id``, ``status`` (one of
    :data:`STATUSES`), ``demo_ids``, ``params``, ``metadata`` (None until
    ready), ``error`` (why it failed or was interrupted), ``created`` /
    ``finished`` [Unix s] and ``arrays`` (the stored array names).
    """

    def __init__(self, db: Database) -> None:
        self._db = db

    def create_pending(
        self, session_id: int, demo_ids: Sequence[int], params: Mapping[str, Any] | None = None
    ) -> int:
        """A model in ``learning`` state; every demonstration id must exist. Returns its id."""
        ids = list(demo_ids)
        if any(isinstance(i, bool) or not isinstance(i, int) for i in ids):
            raise InvalidRecord(f"demo_ids must be a list of integer ids, got {ids!r}")
        params_json = encode_dict(params, "model parameters")
        with self._db.write() as conn:
            require(conn, "sessions", "session", session_id)
            for demo_id in ids:
                require(conn, "demonstrations", "demonstration", demo_id)
            cur = conn.execute(
                "INSERT INTO models (session_id, demo_ids, params, status, created)"
                " VALUES (?, ?, ?, 'learning', ?)",
                (session_id, encode_json(ids, "demo_ids"), params_json, now()),
            )
            assert cur.lastrowid is not None
            return int(cur.lastrowid)

    def save_ready(
        self, model_id: int, arrays: Mapping[str, Any], metadata: Mapping[str, Any]
    ) -> None:
        """Store the learned arrays and metadata and mark the model ``ready`` (one transaction)."""
        blobs = encode_arrays(arrays, "model arrays")
        metadata_json = encode_dict(metadata, "model metadata")
        with self._db.write() as conn:
            self._learning(conn, model_id, "saved as ready")
            write_blobs(conn, "model_arrays", "model_id", model_id, blobs)
            conn.execute(
                "UPDATE models SET status = 'ready', metadata = ?, finished = ? WHERE id = ?",
                (metadata_json, now(), model_id),
            )

    def mark_failed(self, model_id: int, error: str) -> None:
        """Mark a model that could not be learned ``failed``, keeping why."""
        with self._db.write() as conn:
            self._learning(conn, model_id, "marked failed")
            conn.execute(
                "UPDATE models SET status = 'failed', error = ?, finished = ? WHERE id = ?",
                (str(error), now(), model_id),
            )

    def get(self, model_id: int) -> dict[str, Any]:
        with self._db.read() as conn:
            return _info(require(conn, "models", "model", model_id), _names(conn, model_id))

    def load(self, model_id: int) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """The info dict and the arrays of a ``ready`` model."""
        with self._db.read() as conn:
            row = require(conn, "models", "model", model_id)
            if row["status"] != "ready":
                raise InvalidRecord(
                    f"model {model_id} is {row['status']}; only a ready model can be loaded"
                )
            arrays = read_blobs(conn, "model_arrays", "model_id", model_id)
        return _info(row, list(arrays)), arrays

    def list(
        self, session_id: int | None = None, *, status: str | None = None
    ) -> list[dict[str, Any]]:
        """Info dicts, oldest first, optionally of one session and/or one status."""
        status = None if status is None else check_kind(status, "status", STATUSES)
        with self._db.read() as conn:
            rows = select(conn, "models", session_id, status=status)
            return [_info(r, _names(conn, int(r["id"]))) for r in rows]

    @staticmethod
    def _learning(conn: sqlite3.Connection, model_id: int, action: str) -> None:
        row = require(conn, "models", "model", model_id)
        if row["status"] != "learning":
            raise InvalidRecord(
                f"model {model_id} is {row['status']}; only a model being learned can be {action}"
            )


def interrupt_learning(conn: sqlite3.Connection) -> list[int]:
    """Mark every model still ``learning`` ``interrupted`` (inside a write); returns the ids."""
    ids = [int(r[0]) for r in conn.execute("SELECT id FROM models WHERE status = 'learning'")]
    conn.executemany(
        "UPDATE models SET status = 'interrupted', error = ?, finished = ? WHERE id = ?",
        [
            ("the studio stopped while this model was being learned; learn it again", now(), i)
            for i in ids
        ],
    )
    return ids
