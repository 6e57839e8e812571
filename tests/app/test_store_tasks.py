"""The store's tasks: a version-2 store migrates (its sessions are RJ45 sessions), a
session keeps its task, and user-defined tasks survive closing and reopening."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from app.store import DB_NAME, SCHEMA_VERSION, AlreadyExists, NotFound, Store
from app.store._schema import MIGRATIONS


def test_a_version_2_store_migrates_with_rj45_sessions(tmp_path: Path) -> None:
    with sqlite3.connect(tmp_path / DB_NAME) as conn:
        MIGRATIONS[0](conn)
        MIGRATIONS[1](conn)  # the file as LfD Studio wrote it before tasks
        conn.execute("PRAGMA user_version = 2")
        conn.execute("INSERT INTO sessions (name, created) VALUES ('old', 1.0)")
    with Store.open(tmp_path) as store:
        assert store.schema_version == SCHEMA_VERSION == 3
        assert [(s["name"], s["task"]) for s in store.sessions.list()] == [("old", "rj45")]
        assert store.tasks.list() == [] and store.counts()["tasks"] == 0


def test_sessions_and_user_tasks_survive_a_restart(tmp_path: Path) -> None:
    spec = {"name": "peg_hex_store", "part": {"shape": "cylinder", "diameter_mm": 6.0}}
    with Store.open(tmp_path) as store:
        sid = store.sessions.create("pegs", "peg_hex_store")
        store.tasks.add("peg_hex_store", spec)
        with pytest.raises(AlreadyExists, match="peg_hex_store"):
            store.tasks.add("peg_hex_store", spec)
        assert store.sessions.ensure("sample") != sid
    with Store.open(tmp_path) as store:
        assert store.sessions.get(sid)["task"] == "peg_hex_store"
        assert store.sessions.by_name("sample")["task"] == "rj45"
        assert store.tasks.get("peg_hex_store")["spec"] == spec
        assert [t["name"] for t in store.tasks.list()] == ["peg_hex_store"]
        with pytest.raises(NotFound):
            store.tasks.get("nothing")
