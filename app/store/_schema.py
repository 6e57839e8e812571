"""The store's schema and its migrations, keyed by ``PRAGMA user_version``.

``MIGRATIONS[v]`` takes a database at version ``v`` to ``v + 1``. A new
version is one more function appended to the tuple; :func:`migrate` runs the
missing ones in order inside the caller's write transaction, so a failed
migration leaves the file at its old version. Times are Unix seconds (REAL);
JSON columns hold strict JSON text; array blobs are ``.npy`` file bytes.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Callable

from app.store.errors import StoreCorrupt

_V1 = """
CREATE TABLE store_info (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE sessions (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    created REAL NOT NULL
);
CREATE TABLE demonstrations (
    id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('recording', 'complete', 'incomplete')),
    metadata TEXT NOT NULL,
    samples INTEGER NOT NULL DEFAULT 0,
    t_first REAL,
    t_last REAL,
    peak_force_n REAL NOT NULL DEFAULT 0.0,
    created REAL NOT NULL,
    finished REAL
);
CREATE INDEX demonstrations_session ON demonstrations(session_id);
CREATE INDEX demonstrations_status ON demonstrations(status);
CREATE TABLE demo_arrays (
    demo_id INTEGER NOT NULL REFERENCES demonstrations(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (demo_id, name)
);
CREATE TABLE demo_chunks (
    demo_id INTEGER NOT NULL REFERENCES demonstrations(id) ON DELETE CASCADE,
    seq INTEGER NOT NULL,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (demo_id, seq, name)
);
CREATE TABLE models (
    id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    demo_ids TEXT NOT NULL,
    params TEXT NOT NULL,
    metadata TEXT,
    status TEXT NOT NULL CHECK (status IN ('learning', 'ready', 'failed', 'interrupted')),
    error TEXT,
    created REAL NOT NULL,
    finished REAL
);
CREATE INDEX models_session ON models(session_id);
CREATE INDEX models_status ON models(status);
CREATE TABLE model_arrays (
    model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (model_id, name)
);
CREATE TABLE runs (
    id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    model_id INTEGER REFERENCES models(id) ON DELETE SET NULL,
    kind TEXT NOT NULL CHECK (kind IN ('run', 'experiment')),
    params TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN
        ('queued', 'running', 'succeeded', 'failed', 'stopped', 'interrupted')),
    progress REAL NOT NULL DEFAULT 0.0 CHECK (progress >= 0.0 AND progress <= 1.0),
    outcome TEXT,
    created REAL NOT NULL,
    started REAL,
    finished REAL
);
CREATE INDEX runs_session ON runs(session_id);
CREATE INDEX runs_status ON runs(status);
CREATE TABLE run_traces (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (run_id, name)
);
CREATE TABLE events (
    id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    t REAL NOT NULL,
    kind TEXT NOT NULL,
    reason TEXT NOT NULL DEFAULT '',
    data TEXT,
    created REAL NOT NULL
);
CREATE INDEX events_run ON events(run_id, id);
"""


def _v0_to_v1(conn: sqlite3.Connection) -> None:
    """Create every table (an empty or brand-new file)."""
    for statement in _V1.split(";"):
        if statement.strip():
            conn.execute(statement)


_V2 = """
CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
    model_id INTEGER REFERENCES models(id) ON DELETE SET NULL,
    design TEXT NOT NULL,
    backend TEXT NOT NULL,
    cases INTEGER NOT NULL CHECK (cases >= 1),
    status TEXT NOT NULL CHECK (status IN
        ('queued', 'running', 'succeeded', 'failed', 'stopped', 'interrupted')),
    error TEXT,
    created REAL NOT NULL,
    started REAL,
    finished REAL
);
CREATE INDEX sweeps_session ON sweeps(session_id);
CREATE INDEX sweeps_status ON sweeps(status);
CREATE TABLE sweep_cases (
    sweep_id INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL CHECK (idx >= 0),
    outcome TEXT NOT NULL,
    row TEXT NOT NULL,
    created REAL NOT NULL,
    PRIMARY KEY (sweep_id, idx)
);
"""


def _v1_to_v2(conn: sqlite3.Connection) -> None:
    """Robustness sweeps: one ``sweeps`` row per design, one ``sweep_cases`` row per case."""
    for statement in _V2.split(";"):
        if statement.strip():
            conn.execute(statement)


_V3 = """
ALTER TABLE sessions ADD COLUMN task TEXT NOT NULL DEFAULT 'rj45';
CREATE TABLE tasks (
    name TEXT PRIMARY KEY,
    spec TEXT NOT NULL,
    created REAL NOT NULL
);
"""


def _v2_to_v3(conn: sqlite3.Connection) -> None:
    """Assembly tasks: every session names its task (existing ones the RJ45 jack, the only
    task there was), and the tasks users define are kept (name, specification as JSON)."""
    for statement in _V3.split(";"):
        if statement.strip():
            conn.execute(statement)


#: ``MIGRATIONS[v]`` upgrades a database from version ``v`` to ``v + 1``.
MIGRATIONS: tuple[Callable[[sqlite3.Connection], None], ...] = (
    _v0_to_v1,
    _v1_to_v2,
    _v2_to_v3,
)

#: The schema version this code reads and writes.
SCHEMA_VERSION = len(MIGRATIONS)

#: Tables, in the order :meth:`app.store.Store.counts` reports them.
TABLES = (
    "sessions",
    "demonstrations",
    "demo_arrays",
    "demo_chunks",
    "models",
    "model_arrays",
    "runs",
    "run_traces",
    "events",
    "sweeps",
    "sweep_cases",
    "tasks",
)


def version(conn: sqlite3.Connection) -> int:
    return int(conn.execute("PRAGMA user_version").fetchone()[0])


def migrate(conn: sqlite3.Connection, path: str) -> tuple[int, int]:
    """Bring the database to :data:`SCHEMA_VERSION`; call inside a write transaction.

    Returns:
        ``(version before, version after)``.

    Raises:
        StoreCorrupt: the file was written by a newer schema than this code knows.
    """
    before = version(conn)
    if before > SCHEMA_VERSION:
        raise StoreCorrupt(
            f"the store {path} has schema version {before}, newer than this LfD Studio "
            f"understands (up to {SCHEMA_VERSION}); upgrade LfD Studio or use another --data folder"
        )
    for v in range(before, SCHEMA_VERSION):
        MIGRATIONS[v](conn)
        conn.execute(f"PRAGMA user_version = {v + 1}")
    return before, SCHEMA_VERSION
