"""Demonstrations: finished ones added whole, and recordings streamed chunk by chunk.

A recording is a ``demonstrations`` row with status ``recording`` whose
samples arrive as chunks (one transaction each). :meth:`finish_recording`
replaces the chunks with the final arrays in one transaction. If the process
dies first, :func:`recover_recordings` (run when the store opens) turns the
chunks written so far into an ``incomplete`` demonstration that is kept.
"""

from __future__ import annotations

import math
import sqlite3
from collections.abc import Mapping, Sequence
from typing import Any

from app.store._chunks import assemble, store_chunk, validate_chunk
from app.store._codec import decode_json, encode_arrays, encode_json
from app.store._db import Database
from app.store._rows import check_kind, check_name, now, read_blobs, require, select, write_blobs
from app.store.errors import InvalidRecord
from sim.errors import InvalidDemonstration
from sim.teaching.demonstration import Demonstration

STATUSES = ("recording", "complete", "incomplete")


def _info(row: sqlite3.Row) -> dict[str, Any]:
    meta = decode_json(row["metadata"])
    t_first, t_last = row["t_first"], row["t_last"]
    return {
        "id": row["id"],
        "session_id": row["session_id"],
        "name": row["name"],
        "status": row["status"],
        "complete": row["status"] == "complete",
        "recording": row["status"] == "recording",
        "recovered": bool(meta.get("recovered", False)),
        "created": row["created"],
        "finished": row["finished"],
        "samples": row["samples"],
        "duration_s": 0.0 if t_first is None else t_last - t_first,
        "peak_force_n": row["peak_force_n"],
        "success": bool(meta.get("success", False)),
        "source": meta.get("source"),
        "rate": meta.get("rate"),
        "scale": meta.get("scale"),
        "seed": meta.get("seed"),
        "meta": meta.get("meta", {}),
        # the assembly task it was recorded in (the recorder names it; before tasks: RJ45)
        "task": str((meta.get("meta") or {}).get("task") or "rj45"),
    }


def _check_demonstration(value: object) -> Demonstration:
    if not isinstance(value, Demonstration):
        raise InvalidRecord(
            f"expected a sim.teaching.demonstration.Demonstration, got {type(value).__name__}"
        )
    return value


def _write_final(conn: sqlite3.Connection, demo_id: int, demo: Demonstration, **extra: Any) -> None:
    """Store ``demo``'s arrays and summary as the final content of row ``demo_id``."""
    metadata = encode_json({**demo.metadata(), **extra}, "the demonstration's metadata")
    write_blobs(conn, "demo_arrays", "demo_id", demo_id, encode_arrays(demo.arrays(), "arrays"))
    conn.execute(
        "UPDATE demonstrations SET status = ?, metadata = ?, samples = ?, t_first = ?, t_last = ?,"
        " peak_force_n = ?, finished = ? WHERE id = ?",
        (
            "complete" if demo.complete else "incomplete",
            metadata,
            demo.samples,
            float(demo.t[0]),
            float(demo.t[-1]),
            demo.peak_force,
            now(),
            demo_id,
        ),
    )


def _insert(conn: sqlite3.Connection, session_id: int, name: str | None, metadata: str) -> int:
    require(conn, "sessions", "session", session_id)
    cur = conn.execute(
        "INSERT INTO demonstrations (session_id, name, status, metadata, created)"
        " VALUES (?, ?, 'recording', ?, ?)",
        (session_id, name or "", metadata, now()),
    )
    assert cur.lastrowid is not None
    demo_id = int(cur.lastrowid)
    if name is None:
        conn.execute(
            "UPDATE demonstrations SET name = ? WHERE id = ?", (f"demo {demo_id}", demo_id)
        )
    return demo_id


class Demonstrations:
    """The ``demonstrations`` table with its arrays and recording chunks.

    Info dicts have ``id``, ``session_id``, ``name``, ``status`` (one of
    :data:`STATUSES`), ``complete``, ``recording``, ``recovered`` (assembled
    from chunks after a crash), ``created`` / ``finished`` [Unix s],
    ``samples``, ``duration_s`` [s], ``peak_force_n`` [N], ``success``,
    ``source``, ``rate`` [Hz], ``scale``, ``seed`` and ``meta``.
    """

    def __init__(self, db: Database) -> None:
        self._db = db

    # -- whole demonstrations --------------------------------------------------

    def add(self, session_id: int, demonstration: Demonstration, *, name: str | None = None) -> int:
        """Store a finished demonstration; returns its id (default name ``"demo <id>"``)."""
        demo = _check_demonstration(demonstration)
        name = None if name is None else check_name(name, "a demonstration name")
        with self._db.write() as conn:
            demo_id = _insert(conn, session_id, name, "{}")
            _write_final(conn, demo_id, demo)
        return demo_id

    def add_many(
        self,
        session_id: int,
        demonstrations: Sequence[Demonstration],
        names: Sequence[str | None],
    ) -> list[int]:
        """Store finished demonstrations in one transaction: all of them or none; their ids."""
        demos = [_check_demonstration(d) for d in demonstrations]
        checked = [None if n is None else check_name(n, "a demonstration name") for n in names]
        ids = []
        with self._db.write() as conn:
            for demo, name in zip(demos, checked, strict=True):
                ids.append(_insert(conn, session_id, name, "{}"))
                _write_final(conn, ids[-1], demo)
        return ids

    def info(self, demo_id: int) -> dict[str, Any]:
        with self._db.read() as conn:
            return _info(require(conn, "demonstrations", "demonstration", demo_id))

    def get(self, demo_id: int) -> tuple[dict[str, Any], Demonstration]:
        """The info dict and the demonstration (a recording: the chunks so far).

        Raises:
            NotFound: no demonstration ``demo_id``.
            InvalidRecord: a recording with fewer than 2 samples so far.
        """
        with self._db.read() as conn:
            row = require(conn, "demonstrations", "demonstration", demo_id)
            arrays = read_blobs(conn, "demo_arrays", "demo_id", demo_id) or assemble(conn, demo_id)
        metadata = decode_json(row["metadata"])
        if row["status"] != "complete":
            metadata["complete"] = False
        try:
            return _info(row), Demonstration.from_arrays(arrays, metadata)
        except InvalidDemonstration as exc:
            raise InvalidRecord(f"demonstration {demo_id} cannot be loaded yet: {exc}") from exc

    def list(
        self, session_id: int | None = None, *, status: str | None = None
    ) -> list[dict[str, Any]]:
        """Info dicts, oldest first, optionally of one session and/or one status."""
        status = None if status is None else check_kind(status, "status", STATUSES)
        with self._db.read() as conn:
            return [_info(r) for r in select(conn, "demonstrations", session_id, status=status)]

    def delete(self, demo_id: int) -> None:
        """Delete a demonstration (or a recording) with its arrays and chunks.

        Allowed even when a model was learned from it: models keep their own
        arrays and the list of the demonstration ids they came from.
        """
        with self._db.write() as conn:
            require(conn, "demonstrations", "demonstration", demo_id)
            conn.execute("DELETE FROM demonstrations WHERE id = ?", (demo_id,))

    # -- recording ---------------------------------------------------------------

    def begin_recording(
        self, session_id: int, meta: Mapping[str, Any], *, name: str | None = None
    ) -> int:
        """Start a recording; returns the id of its ``recording`` row.

        Args:
            session_id: the session it belongs to.
            meta: the demonstration's metadata as known at the start:
                ``rate`` [Hz] (required), and optionally ``scale``, ``source``,
                ``seed``, ``meta``, as :class:`Demonstration` names them.
            name: display name (default ``"demo <id>"``).
        """
        if not isinstance(meta, Mapping):
            raise InvalidRecord(f"recording metadata must be a mapping, got {type(meta).__name__}")
        rate = meta.get("rate")
        if (
            isinstance(rate, bool)
            or not isinstance(rate, int | float)
            or not (math.isfinite(rate) and rate > 0)
        ):
            raise InvalidRecord(
                f"recording metadata needs 'rate', a positive number of Hz; got {rate!r}"
            )
        metadata = encode_json(
            {**meta, "rate": float(rate), "complete": False}, "recording metadata"
        )
        name = None if name is None else check_name(name, "a demonstration name")
        with self._db.write() as conn:
            return _insert(conn, session_id, name, metadata)

    def append_chunk(self, demo_id: int, arrays: Mapping[str, Any]) -> int:
        """Store the next chunk of a recording (one transaction); returns its samples so far.

        Args:
            arrays: every array of :data:`sim.teaching.demonstration.ARRAY_FIELDS`, each
                with the same number (>= 1) of new samples, times continuing
                strictly after the previous chunk.
        """
        with self._db.write() as conn:
            row = self._recording(conn, demo_id)
            chunk = validate_chunk(demo_id, arrays, row["t_last"])
            store_chunk(conn, demo_id, chunk)
            conn.execute(
                "UPDATE demonstrations SET samples = samples + ?, t_first = COALESCE(t_first, ?),"
                " t_last = ?, peak_force_n = MAX(peak_force_n, ?) WHERE id = ?",
                (chunk.samples, chunk.t_first, chunk.t_last, chunk.peak_force_n, demo_id),
            )
            return int(row["samples"]) + chunk.samples

    def finish_recording(self, demo_id: int, demonstration: Demonstration) -> None:
        """Replace a recording's chunks by the final demonstration, in one transaction.

        The status becomes ``complete``, or ``incomplete`` when
        ``demonstration.complete`` is False (stopped before the task finished).
        """
        demo = _check_demonstration(demonstration)
        with self._db.write() as conn:
            self._recording(conn, demo_id)
            conn.execute("DELETE FROM demo_chunks WHERE demo_id = ?", (demo_id,))
            _write_final(conn, demo_id, demo)

    @staticmethod
    def _recording(conn: sqlite3.Connection, demo_id: int) -> sqlite3.Row:
        row = require(conn, "demonstrations", "demonstration", demo_id)
        if row["status"] != "recording":
            raise InvalidRecord(
                f"demonstration {demo_id} is {row['status']}, not recording; "
                "chunks and finish_recording apply only to a recording begun with begin_recording"
            )
        return row


def recover_recordings(conn: sqlite3.Connection) -> tuple[list[int], list[int]]:
    """Turn every unfinished recording into an incomplete demonstration (inside a write).

    Returns:
        ``(kept, discarded)``: ids assembled from their chunks and marked
        ``incomplete``, and ids dropped because fewer than 2 samples had been
        written (nothing a demonstration can be made of).
    """
    kept: list[int] = []
    discarded: list[int] = []
    rows = conn.execute("SELECT * FROM demonstrations WHERE status = 'recording' ORDER BY id")
    for row in rows.fetchall():
        demo_id = int(row["id"])
        if row["samples"] < 2:
            conn.execute("DELETE FROM demonstrations WHERE id = ?", (demo_id,))
            discarded.append(demo_id)
            continue
        metadata = {**decode_json(row["metadata"]), "complete": False}
        conn.execute("SAVEPOINT recover_recording")
        try:
            demo = Demonstration.from_arrays(assemble(conn, demo_id), metadata)
            conn.execute("DELETE FROM demo_chunks WHERE demo_id = ?", (demo_id,))
            _write_final(conn, demo_id, demo, recovered=True)
        except (sqlite3.Error, InvalidDemonstration):
            # No room to rewrite the arrays (or chunks that do not assemble): keep the
            # chunks, which get() assembles on the fly; never drop what was recorded.
            conn.execute("ROLLBACK TO recover_recording")
            conn.execute(
                "UPDATE demonstrations SET status = 'incomplete', metadata = ?, finished = ?"
                " WHERE id = ?",
                (encode_json({**metadata, "recovered": True}, "metadata"), now(), demo_id),
            )
        conn.execute("RELEASE recover_recording")
        kept.append(demo_id)
    return kept, discarded
