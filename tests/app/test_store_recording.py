"""The studio's SQLite store, continued: recording in chunks, crashes and recovery,
models and runs, atomicity and concurrency (``test_store.py`` has sessions, folders
and demonstrations; both on real SQLite files in ``tmp_path``)."""

from __future__ import annotations

import inspect
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from app.store import (
    DB_NAME,
    InvalidRecord,
    Store,
)
from sim.teaching.demonstration import ARRAY_FIELDS
from tests.app.store_helpers import CHUNK, REPO, _assert_same_arrays, _chunk, _demo

# -- recording, crashes and recovery -------------------------------------------------


def test_recording_streams_chunks_then_finishes_in_one_step(store: Store, session: int) -> None:
    rec = store.demonstrations.begin_recording(session, {"rate": 100.0, "source": "gizmo"})
    assert store.demonstrations.info(rec)["status"] == "recording"
    for k in range(3):
        assert store.demonstrations.append_chunk(rec, _chunk(k)) == (k + 1) * CHUNK
    info, partial = store.demonstrations.get(rec)  # readable while it records
    want = {n: np.concatenate([_chunk(k)[n] for k in range(3)]) for n in ARRAY_FIELDS}
    _assert_same_arrays(partial.arrays(), want)
    assert info["samples"] == 3 * CHUNK and info["recording"] and not partial.complete
    assert info["duration_s"] == pytest.approx((3 * CHUNK - 1) / 100.0)
    assert store.counts()["demo_chunks"] == 3 * len(ARRAY_FIELDS)

    final = _demo(50, rng_seed=9, source="gizmo", success=True)
    store.demonstrations.finish_recording(rec, final)
    info, back = store.demonstrations.get(rec)
    assert info["status"] == "complete" and info["samples"] == 50
    _assert_same_arrays(back.arrays(), final.arrays())
    assert store.counts()["demo_chunks"] == 0
    with pytest.raises(InvalidRecord, match="not recording"):
        store.demonstrations.append_chunk(rec, _chunk(3))
    with pytest.raises(InvalidRecord, match="not recording"):
        store.demonstrations.finish_recording(rec, final)


def test_bad_chunks_are_refused_and_leave_nothing(store: Store, session: int) -> None:
    with pytest.raises(InvalidRecord, match="rate"):
        store.demonstrations.begin_recording(session, {"source": "gizmo"})
    rec = store.demonstrations.begin_recording(session, {"rate": 100.0})
    store.demonstrations.append_chunk(rec, _chunk(0))
    before = store.counts()
    missing = {k: v for k, v in _chunk(1).items() if k != "latch"}
    nan = {**_chunk(1), "force": np.full((CHUNK, 3), np.nan)}
    short = {**_chunk(1), "depth": np.zeros(CHUNK - 1)}
    for bad, message in (
        (missing, "missing \\['latch'\\]"),
        ({**_chunk(1), "extra": np.zeros(CHUNK)}, "unexpected \\['extra'\\]"),
        (nan, "NaN"),
        (short, "same number"),
        ({**_chunk(1), "position": np.zeros((CHUNK, 2))}, "shape"),
        (_chunk(0), "t must increase"),  # repeats the times already stored
        ("not a mapping", "mapping"),
    ):
        with pytest.raises(InvalidRecord, match=message):
            store.demonstrations.append_chunk(rec, bad)  # type: ignore[arg-type]
    assert store.counts() == before
    assert store.demonstrations.info(rec)["samples"] == CHUNK


_CHILD = """
import sys
from app.store import Store

{chunk_source}

store = Store.open(sys.argv[1])
sid = store.sessions.ensure()
model = store.models.create_pending(sid, [])
run = store.runs.create(sid, model_id=model, params={{"vibration_hz": 1.0}})
store.runs.update_progress(run, 0.5)
store.runs.add_event(run, 0.25, "state", reason="+")
done = store.runs.create(sid)
store.runs.finish(done, "succeeded")
queued = store.runs.create(sid, kind="experiment")
demo = store.demonstrations.begin_recording(sid, {{"rate": 100.0, "source": "gizmo", "seed": 5}})
print("ids", demo, model, run, done, queued, flush=True)
k = 0
while True:
    store.demonstrations.append_chunk(demo, _chunk(k))
    print("chunk", k, flush=True)
    k += 1
"""


def test_recording_killed_mid_write_is_recovered_incomplete(tmp_path: Path) -> None:
    code = _CHILD.format(chunk_source=textwrap.dedent(inspect.getsource(_chunk)))
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path)],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        ids = child.stdout.readline().split()
        assert ids[:1] == ["ids"], child.stderr.read() if child.stderr else ""
        demo, model, run, done, queued = map(int, ids[1:])
        for _ in range(5):  # five chunks committed; the child keeps writing while we kill it
            assert child.stdout.readline().startswith("chunk")
        os.kill(child.pid, signal.SIGKILL)
        assert child.wait(timeout=10) == -signal.SIGKILL
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        for stream in (child.stdout, child.stderr):
            if stream is not None:
                stream.close()

    with Store.open(tmp_path) as store:
        assert store.recovery.demonstrations == (demo,)
        assert store.recovery.models == (model,)
        assert set(store.recovery.runs) == {run, queued}
        info, partial = store.demonstrations.get(demo)
        assert info["status"] == "incomplete" and info["recovered"] and not partial.complete
        assert partial.source == "gizmo" and partial.seed == 5 and partial.rate == 100.0
        chunks = info["samples"] // CHUNK
        assert chunks >= 5 and info["samples"] == chunks * CHUNK  # whole chunks only
        want = {n: np.concatenate([_chunk(k)[n] for k in range(chunks)]) for n in ARRAY_FIELDS}
        _assert_same_arrays(partial.arrays(), want)
        assert store.counts()["demo_chunks"] == 0  # replaced by the assembled arrays

        assert store.models.get(model)["status"] == "interrupted"
        for rid, was in ((run, "running"), (queued, "queued")):
            got = store.runs.get(rid)
            assert got["status"] == "interrupted" and got["finished"] is not None
            last = store.runs.events(rid)[-1]
            assert last["kind"] == "interrupted" and was in last["reason"]
            assert last["data"] == {"previous_status": was}
        assert store.runs.events(run)[-1]["t"] == 0.25  # at the last known run time
        assert store.runs.get(done)["status"] == "succeeded"  # finished runs untouched
    with Store.open(tmp_path) as store:  # recovery is done once
        assert not store.recovery


def test_unfinished_recordings_after_close(tmp_path: Path) -> None:
    with Store.open(tmp_path) as store:
        sid = store.sessions.ensure()
        kept = store.demonstrations.begin_recording(sid, {"rate": 50.0})
        store.demonstrations.append_chunk(kept, _chunk(0))
        store.demonstrations.append_chunk(kept, _chunk(1))
        one_sample = store.demonstrations.begin_recording(sid, {"rate": 50.0})
        store.demonstrations.append_chunk(one_sample, _chunk(0, size=1))
        with pytest.raises(InvalidRecord, match="at least 2 samples"):
            store.demonstrations.get(one_sample)
        empty = store.demonstrations.begin_recording(sid, {"rate": 50.0})
    with Store.open(tmp_path) as store:
        assert store.recovery.as_dict() == {
            "demonstrations": [kept],
            "discarded": [one_sample, empty],
            "models": [],
            "runs": [],
            "sweeps": [],
        }
        assert [d["id"] for d in store.demonstrations.list()] == [kept]
        assert store.demonstrations.get(kept)[1].samples == 2 * CHUNK
        assert store.counts()["demo_chunks"] == 0


# -- models and runs ------------------------------------------------------------------


def test_models_round_trip(store: Store, session: int) -> None:
    demos = [store.demonstrations.add(session, _demo(rng_seed=s)) for s in range(3)]
    model = store.models.create_pending(session, demos, {"clusters": 10, "components": 12})
    assert store.models.get(model)["status"] == "learning"
    with pytest.raises(InvalidRecord, match="only a ready model"):
        store.models.load(model)
    rng = np.random.default_rng(3)
    arrays = {
        "mean": rng.normal(size=(200, 7)),
        "covariance": rng.normal(size=(200, 3, 3)).astype(np.float32),
        "phase": rng.integers(0, 10, 200).astype(np.int32),
        "mask": rng.random(200) > 0.5,
        "label": np.array(["smmd-dtw"]),
    }
    metadata = {"quality": {"rmse_m": 1.5e-4}, "weights": np.float64(0.5), "n": np.int64(12)}
    store.models.save_ready(model, arrays, metadata)
    info, back = store.models.load(model)
    _assert_same_arrays(back, arrays)
    assert info["status"] == "ready" and info["demo_ids"] == demos
    assert info["params"] == {"clusters": 10, "components": 12}
    assert info["metadata"] == {"quality": {"rmse_m": 1.5e-4}, "weights": 0.5, "n": 12}
    assert info["arrays"] == list(arrays) and store.models.get(model)["arrays"] == list(arrays)
    with pytest.raises(InvalidRecord, match="only a model being learned"):
        store.models.mark_failed(model, "late")

    failed = store.models.create_pending(session, demos[:1])
    store.models.mark_failed(failed, "GMM did not converge")
    assert store.models.get(failed)["error"] == "GMM did not converge"
    assert [m["id"] for m in store.models.list(status="ready")] == [model]
    assert [m["id"] for m in store.models.list(session)] == [model, failed]

    before = store.counts()
    pending = store.models.create_pending(session, demos)
    with pytest.raises(InvalidRecord, match="Python objects"):
        store.models.save_ready(pending, {"ok": np.zeros(3), "bad": np.array([{}, 1])}, {})
    with pytest.raises(InvalidRecord, match="JSON"):
        store.models.save_ready(pending, {"ok": np.zeros(3)}, {"rmse": float("nan")})
    with pytest.raises(InvalidRecord, match="array name"):
        store.models.save_ready(pending, {"../x": np.zeros(3)}, {})
    assert store.models.get(pending)["status"] == "learning"
    assert store.counts() == {**before, "models": before["models"] + 1}


def test_run_lifecycle_traces_and_events(store: Store, session: int) -> None:
    run = store.runs.create(session, params={"force_limit_n": 20.0})
    info = store.runs.get(run)
    assert info["status"] == "queued" and info["active"] and info["progress"] == 0.0
    store.runs.update_progress(run, 0.4)
    assert store.runs.get(run)["status"] == "running"
    assert store.runs.get(run)["started"] is not None
    for bad in (-0.1, 1.5, float("nan"), True):
        with pytest.raises(InvalidRecord, match="progress"):
            store.runs.update_progress(run, bad)
    ids = [store.runs.add_event(run, t, "state", reason=s) for t, s in ((0.1, "+"), (0.2, "-"))]
    store.runs.add_event(run, 0.3, "safety_stop", reason="force", data={"force_n": 31.5})
    assert [e["reason"] for e in store.runs.events(run, after_id=ids[0])] == ["-", "force"]
    assert store.runs.events(run, limit=1)[0]["id"] == ids[0]
    assert store.runs.events(run)[-1]["data"] == {"force_n": 31.5}

    traces = {"t": np.linspace(0, 1, 1001), "force": np.ones((1001, 3)), "state": np.zeros(1001)}
    store.runs.finish(run, "succeeded", outcome={"success": True, "error_mm": 0.3}, traces=traces)
    info = store.runs.get(run)
    assert info["status"] == "succeeded" and not info["active"] and info["progress"] == 1.0
    assert info["outcome"] == {"success": True, "error_mm": 0.3} and info["events"] == 3
    _assert_same_arrays(store.runs.traces(run), traces)
    with pytest.raises(InvalidRecord, match="already succeeded"):
        store.runs.finish(run, "failed")
    with pytest.raises(InvalidRecord, match="already succeeded"):
        store.runs.update_progress(run, 0.5)
    with pytest.raises(InvalidRecord, match="final run status"):
        store.runs.finish(store.runs.create(session), "interrupted")

    experiment = store.runs.create(session, kind="experiment")
    store.runs.mark_running(experiment)
    store.runs.finish(experiment, "stopped", outcome={"reason": "user"})
    assert [r["id"] for r in store.runs.list(kind="experiment")] == [experiment]
    assert [r["id"] for r in store.runs.list(status="stopped")] == [experiment]
    with pytest.raises(InvalidRecord, match="run kind"):
        store.runs.create(session, kind="dance")
    with pytest.raises(InvalidRecord, match="mapping"):
        store.runs.create(session, params=[1, 2])  # type: ignore[arg-type]
    with pytest.raises(InvalidRecord, match="JSON"):
        store.runs.add_event(experiment, 1.0, "x", data={"f": float("inf")})


# -- atomicity and concurrency ----------------------------------------------------------


def _fail_on(path: Path, table: str, name: str) -> None:
    """Make SQLite itself abort any insert of the array ``name`` into ``table``."""
    with sqlite3.connect(path) as conn:
        conn.execute(
            f"CREATE TRIGGER fail_{table} BEFORE INSERT ON {table} WHEN NEW.name = '{name}'"
            " BEGIN SELECT RAISE(ABORT, 'injected failure'); END"
        )


def test_failing_multi_row_writes_leave_nothing_behind(tmp_path: Path) -> None:
    with Store.open(tmp_path) as store:
        sid = store.sessions.ensure()
        rec = store.demonstrations.begin_recording(sid, {"rate": 100.0})
        store.demonstrations.append_chunk(rec, _chunk(0))
        run = store.runs.create(sid)
        model = store.models.create_pending(sid, [])
        for table, name in (("demo_arrays", "latch"), ("run_traces", "b"), ("model_arrays", "b")):
            _fail_on(tmp_path / DB_NAME, table, name)  # "latch" is the last demonstration array
        before = store.counts()
        with pytest.raises(InvalidRecord, match="injected failure"):
            store.demonstrations.add(sid, _demo())
        with pytest.raises(InvalidRecord, match="injected failure"):
            store.demonstrations.finish_recording(rec, _demo())
        with pytest.raises(InvalidRecord, match="injected failure"):
            store.runs.finish(run, "succeeded", traces={"a": np.zeros(3), "b": np.ones(3)})
        with pytest.raises(InvalidRecord, match="injected failure"):
            store.models.save_ready(model, {"a": np.zeros(3), "b": np.ones(3)}, {"q": 1})
        assert store.counts() == before
        assert store.demonstrations.info(rec)["status"] == "recording"  # chunks still there
        assert store.runs.get(run)["status"] == "queued"
        assert store.models.get(model)["status"] == "learning"
        store.demonstrations.append_chunk(rec, _chunk(1))

    # Recovery cannot rewrite the arrays either: it keeps the chunks and still opens.
    with Store.open(tmp_path) as store:
        assert store.recovery.demonstrations == (rec,)
        info, partial = store.demonstrations.get(rec)
        assert info["status"] == "incomplete" and info["recovered"]
        want = {n: np.concatenate([_chunk(k)[n] for k in range(2)]) for n in ARRAY_FIELDS}
        _assert_same_arrays(partial.arrays(), want)
        assert store.counts()["demo_chunks"] == 2 * len(ARRAY_FIELDS)


def test_concurrent_writers_lose_nothing(store: Store, session: int) -> None:
    threads, per_thread = 4, 15
    errors: list[BaseException] = []
    stop = threading.Event()

    def write(worker: int) -> None:
        try:
            for i in range(per_thread):
                store.demonstrations.add(session, _demo(30, rng_seed=worker * 100 + i))
                run = store.runs.create(session)
                for t in range(3):
                    store.runs.add_event(run, float(t), "tick", data={"worker": worker})
                store.runs.finish(run, "succeeded", traces={"x": np.full(5, worker)})
                store.sessions.ensure(f"worker {worker % 2}")
        except BaseException as exc:
            errors.append(exc)

    def read() -> None:
        try:
            while not stop.is_set():
                for info in store.demonstrations.list(session):
                    assert info["samples"] == 30
                store.counts()
        except BaseException as exc:
            errors.append(exc)

    reader = threading.Thread(target=read)
    reader.start()
    workers = [threading.Thread(target=write, args=(w,)) for w in range(threads)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    stop.set()
    reader.join()
    assert not errors, errors
    n = threads * per_thread
    counts = store.counts()
    assert counts["demonstrations"] == n and counts["demo_arrays"] == n * len(ARRAY_FIELDS)
    assert counts["runs"] == n and counts["events"] == 3 * n and counts["run_traces"] == n
    assert counts["sessions"] == 3
    assert all(r["status"] == "succeeded" for r in store.runs.list())
