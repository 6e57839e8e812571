"""Faults: kills mid-work, corrupt uploads, a data path that is a file, a full store.

``test_api_crash.py`` covers each SIGKILL on its own (recording, run,
learning); here they hit one store that already holds committed work, and
after every restart that work must be exactly as it was (every row, every
array), the interrupted work marked, and the server's log clean.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
import zipfile
from typing import Any

import numpy as np
import pytest

from tests.app.conftest import wait_job, wait_run
from tests.app.test_hardening_access import run_serve
from tests.support import wait_for

JSON = {"content-type": "application/json"}
NPZ = {"content-type": "application/octet-stream"}
CSV = {"content-type": "text/csv"}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def rest_snapshot(http: Any, ids: dict[str, list[int]]) -> dict[str, Any]:
    """The committed rows ``ids`` as the API shows them, arrays as digests."""
    out: dict[str, Any] = {}
    for demo_id in ids["demos"]:
        info = http.get(f"/api/demos/{demo_id}").json()
        data = http.get(f"/api/demos/{demo_id}/data", params={"format": "npz"}).content
        out[f"demo {demo_id}"] = (info, _sha(data))
    for model_id in ids["models"]:
        info = http.get(f"/api/models/{model_id}").json()
        out[f"model {model_id}"] = (info, _sha(http.get(f"/api/models/{model_id}/data").content))
    for run_id in ids["runs"]:
        run = http.get(f"/api/runs/{run_id}").json()
        out[f"run {run_id}"] = (run, _sha(json.dumps(run["traces"]).encode()))
    out["sessions"] = [(s["id"], s["name"], s["created"]) for s in http.get("/api/sessions").json()]
    return out


def assert_clean_log(text: str) -> None:
    assert "LfD Studio is running" in text, text[-3000:]
    for bad in ("Traceback", "ERROR", "CRITICAL", "internal_error"):
        assert bad not in text, text[-3000:]


def test_sigkill_mid_work_loses_nothing_committed(server):
    srv = server()
    http = srv.http
    assert http.post("/api/sessions", json={"name": "kept"}).status_code == 201
    job = http.post("/api/demos/synthesize", json={"session": "kept", "count": 2, "seed": 7})
    demo_ids = wait_job(http, job.json()["id"])["result"]["demo_ids"]
    learn = {"demo_ids": demo_ids, "clusters": 6, "components": 8}
    model = http.post("/api/models", json=learn, params={"wait": "true"}).json()
    assert model["status"] == "ready", model
    run = http.post("/api/runs", json={"model_id": model["id"], "realtime": False}).json()
    assert not wait_run(http, run["id"])["active"]
    exported = http.get(f"/api/demos/{demo_ids[0]}/data", params={"format": "json"}).content
    imported = http.post("/api/demos", content=exported, headers=JSON, params={"name": "copy"})
    assert imported.status_code == 201, imported.text
    ids = {
        "demos": [*demo_ids, imported.json()["id"]],
        "models": [model["id"]],
        "runs": [run["id"]],
    }
    committed = rest_snapshot(http, ids)

    # In flight at the kill: four learning jobs (one learning, three queued) and a live run.
    learning = [
        http.post("/api/models", json={**learn, "wait": False}).json()["id"] for _ in range(4)
    ]
    live = http.post(
        "/api/runs",
        json={
            "model_id": model["id"],
            "disturbance": {"kind": "vibration", "amplitude_mm": 1.0, "frequency_hz": 1.0},
        },
    ).json()
    wait_for(
        lambda: http.get(f"/api/runs/{live['id']}", params={"traces": "false"}).json(),
        lambda r: r["status"] == "running" and r["progress"] > 0.02,
        timeout=30,
    )
    srv.kill()

    srv2 = server(srv.data_dir)
    http2 = srv2.http
    assert_clean_log(srv2.log())
    assert "recovered after a crash" in srv2.log()
    recovered = http2.get("/api/health").json()["store"]["recovered"]
    assert recovered["runs"] == [live["id"]]
    assert recovered["models"] and set(recovered["models"]) <= set(learning)
    assert learning[-1] in recovered["models"]  # queued behind the others
    for model_id in learning:
        status = http2.get(f"/api/models/{model_id}", params={"reference": "false"}).json()
        assert status["status"] == ("interrupted" if model_id in recovered["models"] else "ready")
    assert http2.get(f"/api/runs/{live['id']}").json()["status"] == "interrupted"
    assert rest_snapshot(http2, ids) == committed

    # Killed while recording: the streamed chunks become an incomplete demonstration.
    demo_id = http2.post("/api/recordings/start", json={"session": "kept"}).json()["id"]
    http2.post("/api/teach/grab")
    for k in range(30):
        http2.post("/api/teach/move", json={"handle": [0.0004 * k, 0.0, -0.0004 * k]})
        time.sleep(0.04)  # a hand's pace: the teaching is the real time being recorded
    srv2.kill()

    srv3 = server(srv.data_dir)
    http3 = srv3.http
    assert_clean_log(srv3.log())
    assert http3.get("/api/health").json()["store"]["recovered"]["demonstrations"] == [demo_id]
    assert http3.get(f"/api/demos/{demo_id}").json()["status"] == "incomplete"
    assert rest_snapshot(http3, ids) == committed
    # Nothing stuck: learning and a run work at once.
    again = http3.post("/api/models", json=learn, params={"wait": "true"}).json()
    assert again["status"] == "ready", again
    r = http3.post("/api/runs", json={"model_id": again["id"], "realtime": False})
    assert r.status_code == 202 and not wait_run(http3, r.json()["id"])["active"]
    assert srv3.terminate() == 0
    assert_clean_log(srv3.log())


def _broken_npz(good: bytes) -> dict[str, bytes]:
    """Ways an .npz can be broken: truncated, corrupted, pickled, text, odd metadata."""
    with np.load(io.BytesIO(good)) as z:
        arrays = {k: z[k] for k in z.files if k != "metadata"}
        meta = json.loads(str(z["metadata"]))

    def npz(**changes: Any) -> bytes:
        buf = io.BytesIO()
        content = {**arrays, "metadata": np.array(json.dumps(meta)), **changes}
        np.savez(buf, **{k: v for k, v in content.items() if v is not None})
        return buf.getvalue()

    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0xFF
    as_zip = io.BytesIO()
    with zipfile.ZipFile(as_zip, "w") as zf:
        zf.writestr("t.npy", b"\x93NUMPY not really")
    return {
        "truncated to half": good[: len(good) // 2],
        "truncated to 100 bytes": good[:100],
        "empty": b"",
        "a flipped byte": bytes(flipped),
        "a zip of garbage": as_zip.getvalue(),
        "pickled objects": npz(t=np.array([{"a": 1}, None], dtype=object)),
        "text arrays": npz(t=np.array(["0.0", "0.01"] * (len(arrays["t"]) // 2))),
        "complex numbers": npz(force=arrays["force"] * 1j),
        "no force": npz(force=None),
        "metadata not JSON": npz(metadata=np.array("{rate: fast")),
        "metadata a list": npz(metadata=np.array("[1, 2]")),
        "rate a string": npz(metadata=np.array(json.dumps({**meta, "rate": "fast"}))),
        "rate negative": npz(metadata=np.array(json.dumps({**meta, "rate": -100}))),
        "seed a string": npz(metadata=np.array(json.dumps({**meta, "seed": "x"}))),
        "source a number": npz(metadata=np.array(json.dumps({**meta, "source": 5}))),
        "scale true": npz(metadata=np.array(json.dumps({**meta, "scale": True}))),
        "NaN in position": npz(position=np.where(arrays["position"] > 0, np.nan, 0.0)),
    }


def _broken_text(good_json: bytes, good_csv: bytes) -> list[tuple[str, bytes, dict[str, str]]]:
    obj = json.loads(good_json)
    ragged = json.loads(good_json)
    ragged["arrays"]["position"][3] = [0.0, 1.0]
    wrong_meta = {**obj, "metadata": {**obj["metadata"], "complete": "yes"}}
    lines = good_csv.decode().splitlines()
    cell = lines[:]
    row = cell[5].split(",")
    cell[5] = ",".join([row[0], "abc", *row[2:]])
    return [
        ("json truncated", good_json[: len(good_json) // 2], JSON),
        ("json ragged", json.dumps(ragged).encode(), JSON),
        ("json metadata types", json.dumps(wrong_meta).encode(), JSON),
        ("json not an object", b"[1, 2, 3]", JSON),
        ("csv truncated mid-row", good_csv[: len(good_csv) // 2 + 7], CSV),
        ("csv a word in a cell", "\n".join(cell).encode(), CSV),
        (
            "csv metadata not JSON",
            b"# metadata: {oops\n" + b"\n".join(good_csv.split(b"\n")[2:]),
            CSV,
        ),
        ("csv binary garbage", bytes(range(256)) * 40, CSV),
        ("csv header only", "\n".join(lines[:3]).encode(), CSV),
    ]


def test_corrupt_or_truncated_demonstration_files_are_refused_clearly(inproc, trained):
    client, studio = inproc
    demo_id = trained["demo_ids"][0]
    good = {
        fmt: client.get(f"/api/demos/{demo_id}/data", params={"format": fmt}).content
        for fmt in ("npz", "json", "csv")
    }
    before = studio.store.counts()
    cases = [(f"npz {k}", v, NPZ) for k, v in _broken_npz(good["npz"]).items()]
    cases += _broken_text(good["json"], good["csv"])
    for name, body, headers in cases:
        r = client.post("/api/demos", content=body, headers=headers)
        assert r.status_code in (400, 422), (name, r.status_code, r.text)
        payload = r.json()
        assert payload["error"] in ("invalid_demonstration", "malformed_json"), (name, payload)
        assert 10 < len(payload["detail"]) < 600 and "\n" not in payload["detail"], (name, payload)
    assert studio.store.counts() == before
    # The untouched files still import (the cases above differ from them by the fault only).
    for fmt, headers in (("npz", NPZ), ("json", JSON), ("csv", CSV)):
        r = client.post("/api/demos", content=good[fmt], headers=headers)
        assert r.status_code == 201, (fmt, r.text)
        assert client.delete(f"/api/demos/{r.json()['id']}").status_code == 204


def test_serve_refuses_a_store_it_cannot_use_in_one_line(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("not a folder")
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "studio.sqlite3").write_bytes(b"garbage " * 2000)
    cases = [
        (["--data", str(a_file)], {}, "exists but is not a folder"),
        (["--data", str(corrupt)], {}, "is not a readable LfD Studio database"),
        (["--data", str(tmp_path / "x")], {"LFD_STUDIO_MAX_STORE_MB": "lots"}, "positive number"),
    ]
    if os.geteuid() != 0:  # root writes anywhere
        read_only = tmp_path / "read-only"
        read_only.mkdir()
        read_only.chmod(0o555)
        cases.append((["--data", str(read_only / "d")], {}, "cannot create the data folder"))
    for args, extra, words in cases:
        env = {**os.environ, "LFD_STUDIO_SAMPLE": "0", **extra}
        env.pop("LFD_STUDIO_TOKEN", None)
        code, out, err = run_serve(*args, "--port", "0", "--viser-port", "0", env=env)
        assert code == 2, (args, out, err)
        assert err.startswith("lfd-studio: error: ") and err.strip().count("\n") == 0, err
        assert words in err, err
        assert "Traceback" not in out + err
    assert a_file.read_text() == "not a folder"


def _demo_npz(samples: int) -> bytes:
    from sim.teaching.demonstration import ARRAY_FIELDS

    arrays: dict[str, np.ndarray] = {
        name: np.zeros((samples, *tail)) for name, tail in ARRAY_FIELDS.items()
    }
    arrays["t"] = np.arange(samples) * 0.01
    arrays["orientation"][:, 0] = 1.0
    arrays["position"][:, 0] = np.linspace(0, 0.01, samples)  # not all zeros: real pages
    buf = io.BytesIO()
    arrays["metadata"] = np.array(json.dumps({"rate": 100.0, "source": "import"}))
    np.savez(buf, **arrays)  # pyright: ignore[reportArgumentType] - names, not options
    return buf.getvalue()


def test_a_full_store_refuses_writes_clearly_and_keeps_what_it_has(server, monkeypatch):
    monkeypatch.setenv("LFD_STUDIO_MAX_STORE_MB", "1")
    srv = server()
    http = srv.http
    # A second studio on the same store is refused in one line (it is locked).
    code, _, err = run_serve("--data", str(srv.data_dir), "--port", "0", "--viser-port", "0")
    assert code == 2 and "already open" in err and err.strip().count("\n") == 0, err
    data = _demo_npz(1500)  # ~270 kB each: the 1 MB store takes two or three
    stored: list[int] = []
    r, before = None, None
    for _ in range(10):
        before = http.get("/api/diagnostics").json()["store"]
        r = http.post("/api/demos", content=data, headers=NPZ)
        if r.status_code != 201:
            break
        stored.append(r.json()["id"])
    assert stored, "not even one demonstration fitted"
    assert r is not None
    assert r.status_code == 503, r.text
    assert r.json()["error"] == "store_full"
    assert "is full" in r.json()["detail"] and "nothing was stored" in r.json()["detail"]
    assert http.get("/api/diagnostics").json()["store"] == before  # rolled back, whole
    assert http.get("/api/health").json()["status"] == "ok"
    kept = {i: http.get(f"/api/demos/{i}/data", params={"format": "npz"}).content for i in stored}
    assert all(len(v) > 0 for v in kept.values())
    assert srv.terminate() == 0
    assert_clean_log(srv.log())

    monkeypatch.delenv("LFD_STUDIO_MAX_STORE_MB")  # room again: the same store takes writes
    srv2 = server(srv.data_dir)
    for demo_id, content in kept.items():
        assert srv2.http.get(f"/api/demos/{demo_id}/data", params={"format": "npz"}).content == (
            content
        )
    assert srv2.http.post("/api/demos", content=data, headers=NPZ).status_code == 201


def test_a_recording_the_store_refuses_says_so(inproc, monkeypatch):
    """Chunks the store refuses (full, read-only) are reported while recording, and the
    demonstration is still kept at the stop if the store takes it then."""
    from app.store import StoreFull

    client, studio = inproc
    demos = studio.store.demonstrations

    def refuse(demo_id: int, arrays: Any) -> int:
        raise StoreFull("the store is full (test)")

    monkeypatch.setattr(demos, "append_chunk", refuse)
    demo_id = client.post("/api/recordings/start", json={}).json()["id"]
    rec = wait_for(
        lambda: client.get("/api/recordings").json(), lambda r: r.get("unsaved_chunks"), 10
    )
    assert rec["store_error"] == "the store is full (test)"
    r = client.post("/api/recordings/stop")
    assert r.status_code == 200 and r.json()["samples"] > 40, r.text
    assert client.delete(f"/api/demos/{demo_id}").status_code == 204


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores file permissions")
def test_a_read_only_store_refuses_to_start(tmp_path, server):
    srv = server()
    srv.terminate()
    db = srv.data_dir / "studio.sqlite3"
    db.chmod(0o444)
    code, _, err = run_serve("--data", str(srv.data_dir), "--port", "0", "--viser-port", "0")
    assert code == 2 and "read-only" in err and err.strip().count("\n") == 0, err
