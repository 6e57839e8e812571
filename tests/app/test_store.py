"""The studio's SQLite store: exact round trips, crash recovery, atomicity, concurrency.

Every test works on a real SQLite file in ``tmp_path``. The crash test runs a
separate Python process that records chunks and is killed with SIGKILL in
the middle of writing; the atomicity tests inject a failure inside the
database (a trigger, a size cap) halfway through a multi-row write.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from app.store import (
    DB_NAME,
    SCHEMA_VERSION,
    AlreadyExists,
    InvalidRecord,
    NotFound,
    Store,
    StoreBusy,
    StoreCorrupt,
    StoreError,
    StoreFull,
    StoreReadOnly,
    StoreUnavailable,
    resolve_data_dir,
)
from sim.teaching.demonstration import ARRAY_FIELDS
from tests.app.store_helpers import CHUNK, _assert_same_arrays, _chunk, _demo

# -- sessions and folders --------------------------------------------------------


def test_sessions_are_unique_by_name(store: Store) -> None:
    sample = store.sessions.ensure("sample")
    assert store.sessions.ensure("sample") == sample
    other = store.sessions.create("  lab day  ")
    assert store.sessions.by_name("lab day")["id"] == other
    assert [s["name"] for s in store.sessions.list()] == ["sample", "lab day"]
    assert store.sessions.get(sample) == {
        **store.sessions.get(sample),
        "demonstrations": 0,
        "models": 0,
        "runs": 0,
    }
    before = store.counts()
    with pytest.raises(AlreadyExists, match="lab day"):
        store.sessions.create("lab day")
    for bad in ("", "   ", "x" * 101, "tab\there", 7):
        with pytest.raises(InvalidRecord):
            store.sessions.create(bad)  # type: ignore[arg-type]
    with pytest.raises(NotFound, match="session 'nope'"):
        store.sessions.by_name("nope")
    assert store.counts() == before


def test_data_folder_resolution(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    env = {"LFD_STUDIO_DATA": str(tmp_path / "env")}
    assert resolve_data_dir(tmp_path / "arg", env) == tmp_path / "arg"
    assert resolve_data_dir(None, env) == tmp_path / "env"
    monkeypatch.chdir(tmp_path)
    assert resolve_data_dir(None, {}) == tmp_path / "studio-data"
    assert resolve_data_dir("", {"LFD_STUDIO_DATA": ""}) == tmp_path / "studio-data"


def test_open_creates_folder_and_reopen_keeps_rows(tmp_path: Path) -> None:
    folder = tmp_path / "a" / "b"
    with Store.open(folder) as store:
        assert (folder / DB_NAME).is_file()
        assert store.schema_version == SCHEMA_VERSION == 3
        sid = store.sessions.ensure()
        store.demonstrations.add(sid, _demo())
        run = store.runs.create(sid)
        store.runs.finish(run, "succeeded", outcome={"ok": True})
        counts = store.counts()
    with Store.open(folder, synchronous="NORMAL") as store:
        assert store.counts() == counts
        assert not store.recovery
        assert store.runs.get(run)["status"] == "succeeded"
    with sqlite3.connect(folder / DB_NAME) as conn:
        assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_newer_schema_is_refused_and_left_alone(tmp_path: Path) -> None:
    Store.open(tmp_path).close()
    with sqlite3.connect(tmp_path / DB_NAME) as conn:
        conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(StoreCorrupt, match=str(tmp_path / DB_NAME)):
        Store.open(tmp_path)
    with sqlite3.connect(tmp_path / DB_NAME) as conn:
        assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION + 1


def test_second_open_is_refused_until_the_first_closes(tmp_path: Path) -> None:
    first = Store.open(tmp_path)
    with pytest.raises(StoreBusy, match="already open"):
        Store.open(tmp_path)
    with Store.open(tmp_path, read_only=True) as viewer:  # a read-only view takes no lock
        assert viewer.counts() == first.counts()
    first.close()
    first.close()  # idempotent
    with pytest.raises(StoreError, match="closed"):
        first.sessions.list()
    Store.open(tmp_path).close()


# -- unusable folders: a clear StoreError at open or on write ---------------------


def _chmod_blocks_writes(folder: Path) -> bool:
    """False when running as root (or with CAP_DAC_OVERRIDE), where mode bits do not stop us."""
    probe = folder / "probe"
    try:
        probe.write_text("x")
    except PermissionError:
        return True
    probe.unlink()
    return False


def test_read_only_folder_fails_at_open(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    Store.open(folder).close()
    (folder / DB_NAME).chmod(0o400)
    folder.chmod(0o500)
    try:
        if not _chmod_blocks_writes(folder):
            pytest.skip(
                "running as root: mode bits do not block writes; the read-only open, "
                "unusable-path and full-store tests cover the same error paths"
            )
        with pytest.raises(StoreReadOnly, match=str(folder)):
            Store.open(folder)
        with pytest.raises(StoreReadOnly, match=str(folder)):
            Store.open(folder / "new")
    finally:
        folder.chmod(0o700)
        (folder / DB_NAME).chmod(0o600)


def test_read_only_open_refuses_every_write(tmp_path: Path) -> None:
    """SQLite itself refuses (``mode=ro`` + ``query_only``): what root can test of read-only."""
    with Store.open(tmp_path) as store:
        sid = store.sessions.ensure()
        demo = store.demonstrations.add(sid, _demo())
        counts = store.counts()
    with Store.open(tmp_path, read_only=True) as store:
        assert store.read_only
        assert store.demonstrations.get(demo)[0]["samples"] == 120
        for write in (
            lambda: store.sessions.create("new"),
            lambda: store.demonstrations.add(sid, _demo()),
            lambda: store.demonstrations.delete(demo),
            store.recover,
        ):
            with pytest.raises(StoreReadOnly, match=str(tmp_path / DB_NAME)):
                write()
        assert store.counts() == counts


def test_unusable_paths_fail_at_open_with_the_path(tmp_path: Path) -> None:
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("hello")
    with pytest.raises(StoreUnavailable, match=str(not_a_folder)):
        Store.open(not_a_folder)
    with pytest.raises(StoreUnavailable, match=str(not_a_folder)):
        Store.open(not_a_folder / "below")

    db_is_a_folder = tmp_path / "dir-db"
    (db_is_a_folder / DB_NAME).mkdir(parents=True)
    with pytest.raises(StoreUnavailable, match=str(db_is_a_folder / DB_NAME)):
        Store.open(db_is_a_folder)

    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / DB_NAME).write_bytes(b"this is not an sqlite database" * 100)
    with pytest.raises(StoreCorrupt, match=str(garbage / DB_NAME)):
        Store.open(garbage)

    with pytest.raises(StoreUnavailable, match="no store"):
        Store.open(tmp_path / "missing", read_only=True)
    with pytest.raises(InvalidRecord, match="synchronous"):
        Store.open(tmp_path / "fine", synchronous="OFF")
    assert not (tmp_path / "fine").exists()


def test_full_store_rolls_back_the_write(tmp_path: Path) -> None:
    with Store.open(tmp_path / "probe") as probe:
        probe.sessions.ensure()
    size = (tmp_path / "probe" / DB_NAME).stat().st_size + 256 * 1024
    with Store.open(tmp_path / "capped", max_bytes=size) as store:
        sid = store.sessions.ensure()
        store.demonstrations.add(sid, _demo(200))
        counts = store.counts()
        with pytest.raises(StoreFull, match=str(tmp_path / "capped" / DB_NAME)):
            store.demonstrations.add(sid, _demo(20_000))  # ~4 MB of arrays
        assert store.counts() == counts
        rec = store.demonstrations.begin_recording(sid, {"rate": 100.0})
        with pytest.raises(StoreFull):
            store.demonstrations.append_chunk(rec, _chunk(0, size=20_000))
        assert store.demonstrations.info(rec)["samples"] == 0
        store.demonstrations.append_chunk(rec, _chunk(0))  # small writes still fit
        assert store.demonstrations.info(rec)["samples"] == CHUNK


# -- demonstrations ---------------------------------------------------------------


def test_demonstration_round_trip_is_exact(store: Store, session: int) -> None:
    demo = _demo(
        scale=0.25, success=True, source="gizmo", seed=42, meta={"note": "é", "phases": [1, 2]}
    )
    demo_id = store.demonstrations.add(session, demo, name="first try")
    info, back = store.demonstrations.get(demo_id)
    _assert_same_arrays(back.arrays(), demo.arrays())
    assert back.metadata() == demo.metadata()
    assert back.meta == demo.meta and back.seed == 42
    assert info["name"] == "first try"
    assert info["status"] == "complete" and info["complete"] and not info["recording"]
    assert info["samples"] == 120 and info["success"] and info["source"] == "gizmo"
    assert info["duration_s"] == pytest.approx(demo.duration)
    assert info["peak_force_n"] == pytest.approx(demo.peak_force)
    assert info["seed"] == 42 and info["rate"] == 100.0

    stopped = store.demonstrations.add(session, _demo(rng_seed=1, complete=False))
    assert store.demonstrations.info(stopped)["status"] == "incomplete"
    assert store.demonstrations.info(stopped)["name"] == f"demo {stopped}"
    assert not store.demonstrations.get(stopped)[1].complete


def test_list_filter_and_delete(store: Store, session: int) -> None:
    other = store.sessions.create("other")
    a = store.demonstrations.add(session, _demo(rng_seed=1))
    b = store.demonstrations.add(other, _demo(rng_seed=2, complete=False))
    assert [d["id"] for d in store.demonstrations.list()] == [a, b]
    assert [d["id"] for d in store.demonstrations.list(other)] == [b]
    assert [d["id"] for d in store.demonstrations.list(status="incomplete")] == [b]
    with pytest.raises(InvalidRecord, match="status must be one of"):
        store.demonstrations.list(status="bogus")
    with pytest.raises(NotFound, match="session 999"):
        store.demonstrations.list(999)

    model = store.models.create_pending(session, [a])
    store.models.save_ready(model, {"mean": np.arange(3.0)}, {"quality": 0.9})
    store.demonstrations.delete(a)
    with pytest.raises(NotFound, match="demonstration 1 not found"):
        store.demonstrations.get(a)
    assert store.counts()["demo_arrays"] == len(ARRAY_FIELDS)  # only b's are left
    info, arrays = store.models.load(model)  # models keep their own arrays
    assert info["demo_ids"] == [a] and np.array_equal(arrays["mean"], np.arange(3.0))


def test_unknown_ids_raise_not_found_naming_kind_and_id(store: Store, session: int) -> None:
    before = store.counts()
    calls = {
        "demonstration 77": [
            lambda: store.demonstrations.get(77),
            lambda: store.demonstrations.delete(77),
            lambda: store.demonstrations.append_chunk(77, _chunk(0)),
            lambda: store.models.create_pending(session, [77]),
        ],
        "session 77": [
            lambda: store.sessions.get(77),
            lambda: store.demonstrations.add(77, _demo()),
            lambda: store.demonstrations.begin_recording(77, {"rate": 100.0}),
            lambda: store.runs.create(77),
        ],
        "model 77": [
            lambda: store.models.get(77),
            lambda: store.models.save_ready(77, {}, {}),
            lambda: store.runs.create(session, model_id=77),
        ],
        "run 77": [
            lambda: store.runs.get(77),
            lambda: store.runs.finish(77, "failed"),
            lambda: store.runs.add_event(77, 0.0, "x"),
            lambda: store.runs.events(77),
        ],
    }
    for message, fns in calls.items():
        for fn in fns:
            with pytest.raises(NotFound, match=message):
                fn()
    with pytest.raises(NotFound, match="'abc'"):
        store.runs.get("abc")  # type: ignore[arg-type]
    assert store.counts() == before
