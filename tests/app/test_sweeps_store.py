"""The sweeps table: a version-1 store migrates keeping its rows; rows, recovery, reopen."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from app.store import DB_NAME, SCHEMA_VERSION, InvalidRecord, Store
from app.store._schema import MIGRATIONS


def test_a_version_1_store_opens_and_gains_the_sweeps_tables(tmp_path: Path) -> None:
    tmp_path.mkdir(exist_ok=True)
    with sqlite3.connect(tmp_path / DB_NAME) as conn:
        MIGRATIONS[0](conn)  # the file as LfD Studio wrote it before sweeps
        conn.execute("PRAGMA user_version = 1")
        conn.execute("INSERT INTO sessions (name, created) VALUES ('old', 1.0)")
    with Store.open(tmp_path) as store:
        assert store.schema_version == SCHEMA_VERSION == 3
        assert [s["name"] for s in store.sessions.list()] == ["old"]
        assert store.counts()["sweeps"] == 0 and store.counts()["sweep_cases"] == 0


def test_rows_recovery_and_reopen(tmp_path: Path) -> None:
    with Store.open(tmp_path) as store:
        sid = store.sessions.ensure()
        sweep = store.sweeps.create(
            sid, model_id=None, design={"grid": {}}, backend="serial", cases=3
        )
        store.sweeps.mark_running(sweep)
        store.sweeps.add_row(sweep, {"index": 2, "outcome": "success", "x": 1})
        store.sweeps.add_row(sweep, {"index": 0, "outcome": "stopped"})
        store.sweeps.add_row(sweep, {"index": 0, "outcome": "error", "error": "again"})
        with pytest.raises(InvalidRecord, match="beyond"):
            store.sweeps.add_row(sweep, {"index": 3, "outcome": "success"})
        with pytest.raises(InvalidRecord, match="can resume"):
            store.sweeps.reopen(sweep)
        info = store.sweeps.get(sweep)
        assert info["done"] == 2 and info["outcomes"] == {"error": 1, "success": 1}
        assert [r["index"] for r in store.sweeps.rows(sweep)] == [0, 2]
    with Store.open(tmp_path) as store:  # as after a crash: it was running
        assert store.recovery.sweeps == (sweep,)
        info = store.sweeps.get(sweep)
        assert info["status"] == "interrupted" and info["done"] == 2 and "resume" in info["error"]
        assert store.sweeps.done_indices(sweep) == {0, 2}
        store.sweeps.reopen(sweep)
        store.sweeps.mark_running(sweep)
        store.sweeps.add_row(sweep, {"index": 1, "outcome": "failed"})
        store.sweeps.finish(sweep, "succeeded")
        assert store.sweeps.get(sweep)["progress"] == 1.0
        with pytest.raises(InvalidRecord, match="only a queued or running sweep"):
            store.sweeps.add_row(sweep, {"index": 1, "outcome": "failed"})
