"""Recording chunks: validation on the way in, concatenation on the way out.

A chunk is one slice of a recording in progress: every array of
:data:`sim.teaching.demonstration.ARRAY_FIELDS`, with the same number of samples
(at least one), finite, and times that continue strictly after the previous
chunk. Validating each chunk as it arrives is what makes a recording that
was cut off by a crash assemble into a valid (incomplete) demonstration.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from app.store._codec import decode_array, encode_array
from app.store.errors import InvalidRecord
from sim.teaching.demonstration import ARRAY_FIELDS


class Chunk(NamedTuple):
    """A validated chunk: float64 arrays plus the summary the demonstration row keeps."""

    arrays: dict[str, np.ndarray]
    samples: int
    t_first: float
    t_last: float
    peak_force_n: float


def validate_chunk(demo_id: int, arrays: Mapping[str, Any], t_last: float | None) -> Chunk:
    """Check one chunk of recording ``demo_id`` whose previous sample time was ``t_last`` [s]."""
    what = f"a chunk of demonstration {demo_id}"
    if not isinstance(arrays, Mapping):
        raise InvalidRecord(f"{what} must be a mapping of array name to array")
    missing = [k for k in ARRAY_FIELDS if k not in arrays]
    extra = [k for k in arrays if k not in ARRAY_FIELDS]
    if missing or extra:
        raise InvalidRecord(
            f"{what} must have exactly the arrays {list(ARRAY_FIELDS)}; "
            f"missing {missing}, unexpected {extra}"
        )
    out: dict[str, np.ndarray] = {}
    n: int | None = None
    for name, tail in ARRAY_FIELDS.items():
        try:
            arr = np.asarray(arrays[name], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidRecord(f"{what}: {name} is not numeric: {exc}") from exc
        if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail:
            raise InvalidRecord(f"{what}: {name} must have shape (n, *{tail}), got {arr.shape}")
        n = arr.shape[0] if n is None else n
        if arr.shape[0] != n or n == 0:
            raise InvalidRecord(f"{what}: every array needs the same number (>= 1) of samples")
        if not np.all(np.isfinite(arr)):
            raise InvalidRecord(f"{what}: {name} contains NaN or inf samples")
        out[name] = arr
    t = out["t"]
    if np.any(np.diff(t) <= 0) or (t_last is not None and t[0] <= t_last):
        raise InvalidRecord(
            f"{what}: t must increase strictly, within the chunk and after the previous "
            f"chunk's last sample (t = {t_last} s)"
        )
    peak = float(np.max(np.linalg.norm(out["force"], axis=1)))
    assert n is not None
    return Chunk(out, n, float(t[0]), float(t[-1]), peak)


def store_chunk(conn: sqlite3.Connection, demo_id: int, chunk: Chunk) -> int:
    """Insert ``chunk`` as the next sequence number of ``demo_id``; returns that number."""
    row = conn.execute(
        "SELECT COALESCE(MAX(seq), -1) + 1 FROM demo_chunks WHERE demo_id = ?", (demo_id,)
    ).fetchone()
    seq = int(row[0])
    conn.executemany(
        "INSERT INTO demo_chunks (demo_id, seq, name, data) VALUES (?, ?, ?, ?)",
        [(demo_id, seq, name, encode_array(name, a)) for name, a in chunk.arrays.items()],
    )
    return seq


def assemble(conn: sqlite3.Connection, demo_id: int) -> dict[str, np.ndarray]:
    """The chunks of ``demo_id`` concatenated in order (empty arrays if there are none)."""
    parts: dict[str, list[np.ndarray]] = {name: [] for name in ARRAY_FIELDS}
    rows = conn.execute(
        "SELECT name, data FROM demo_chunks WHERE demo_id = ? ORDER BY seq", (demo_id,)
    )
    for name, data in rows:
        parts.setdefault(name, []).append(decode_array(name, data))
    return {
        name: np.concatenate(chunks) if chunks else np.zeros((0, *ARRAY_FIELDS.get(name, ())))
        for name, chunks in parts.items()
    }
