"""Limits: body sizes, samples per demonstration, expanding archives, busy job lanes.

Over the shared in-process app (real simulation thread, real SQLite). Each
over-limit request is answered 413 / 422 / 429 with a detail that says the
limit, and changes no table of the store. Limits are lowered with
``monkeypatch`` where the real one would need a large file; the real 200,000
samples is checked once on an ``.npz`` (only its headers are read).
"""

from __future__ import annotations

import io
import json
import threading

import numpy as np
import pytest

from app import limits
from app.services import demo_formats
from sim.teaching.demonstration import ARRAY_FIELDS
from tests.support import wait_for

JSON = {"content-type": "application/json"}
NPZ = {"content-type": "application/octet-stream"}


def _arrays(n: int) -> dict[str, np.ndarray]:
    """``n`` samples of a valid, motionless demonstration (100 Hz)."""
    out = {}
    for name, tail in ARRAY_FIELDS.items():
        out[name] = np.zeros((n, *tail))
    out["t"] = np.arange(n) * 0.01
    out["orientation"][:, 0] = 1.0
    return out


def _npz(arrays: dict[str, np.ndarray], meta: dict | None = None, compressed=False) -> bytes:
    buf = io.BytesIO()
    save = np.savez_compressed if compressed else np.savez
    fields = {**arrays, "metadata": np.array(json.dumps(meta or {"rate": 100.0}))}
    save(buf, **fields)  # pyright: ignore[reportArgumentType] - names, not options
    return buf.getvalue()


def _json(n: int) -> bytes:
    obj = {"metadata": {"rate": 100.0}, "arrays": {k: v.tolist() for k, v in _arrays(n).items()}}
    return json.dumps(obj).encode()


def _csv(n: int) -> bytes:
    table = np.concatenate([a.reshape(n, -1) for a in _arrays(n).values()], axis=1)
    lines = [demo_formats.CSV_MAGIC, ",".join(demo_formats.csv_columns())]
    lines += [",".join(map(repr, row)) for row in table.tolist()]
    return ("\n".join(lines) + "\n").encode()


def _chunks(total: int, size: int = 1024 * 1024):
    sent = 0
    while sent < total:
        part = min(size, total - sent)
        sent += part
        yield b" " * part


def test_health_reports_the_limits_and_whether_a_token_is_needed(inproc):
    client, _ = inproc
    health = client.get("/api/health").json()
    assert health["auth_required"] is False
    assert health["limits"] == {
        "max_body_bytes": 1024 * 1024,
        "max_upload_bytes": 64 * 1024 * 1024,
        "max_samples": 200_000,
        "max_npz_bytes": limits.MAX_NPZ_BYTES,
    }


def test_a_chunked_body_over_the_limit_is_refused_while_it_arrives(inproc):
    """No Content-Length to check up front: the guard counts the chunks (1 MiB limit)."""
    client, studio = inproc
    before = studio.store.counts()
    r = client.post("/api/teach/move", content=_chunks(limits.MAX_BODY + 1), headers=JSON)
    assert r.status_code == 413 and r.json()["error"] == "payload_too_large"
    assert f"larger than {limits.MAX_BODY} bytes" in r.json()["detail"]
    # A small chunked body still reaches the route (which reads it as usual).
    body = json.dumps({"handle": [0, 0, 0]}).encode()
    r = client.post("/api/teach/move", content=iter([body[:5], body[5:]]), headers=JSON)
    assert r.status_code == 409 and r.json()["error"] == "handle_not_held"
    # Uploads have their own, larger limit, counted while streaming as well.
    r = client.post("/api/demos", content=_chunks(limits.MAX_UPLOAD + 1), headers=JSON)
    assert r.status_code == 413 and str(limits.MAX_UPLOAD) in r.json()["detail"]
    assert studio.store.counts() == before


def test_more_samples_than_the_limit_are_refused_in_every_format(inproc, monkeypatch):
    client, studio = inproc
    before = studio.store.counts()
    # The real limit on an .npz: refused from its headers, before any array is loaded.
    r = client.post("/api/demos", content=_npz(_arrays(limits.MAX_SAMPLES + 1)), headers=NPZ)
    assert r.status_code == 413 and r.json()["error"] == "payload_too_large"
    assert "200001 samples; at most 200000" in r.json()["detail"]
    monkeypatch.setattr(limits, "MAX_SAMPLES", 50)
    for content, kind in ((_json(51), "application/json"), (_csv(51), "text/csv")):
        r = client.post("/api/demos", content=content, headers={"content-type": kind})
        assert r.status_code == 413, (kind, r.text)
        assert "51 samples; at most 50" in r.json()["detail"], kind
    assert studio.store.counts() == before
    r = client.post("/api/demos", content=_json(50), headers=JSON, params={"name": "at limit"})
    assert r.status_code == 201, r.text
    assert r.json()["samples"] == 50
    assert client.delete(f"/api/demos/{r.json()['id']}").status_code == 204


def test_an_npz_that_would_expand_beyond_the_limit_is_refused(inproc, monkeypatch):
    client, studio = inproc
    before = studio.store.counts()
    monkeypatch.setattr(limits, "MAX_NPZ_BYTES", 1_000_000)
    bomb = _npz(_arrays(20_000), compressed=True)  # 3.5 MB of zeros in ~100 kB
    assert len(bomb) < 200_000
    r = client.post("/api/demos", content=bomb, headers=NPZ)
    assert r.status_code == 413 and "expands to more than 1000000 bytes" in r.json()["detail"]
    assert studio.store.counts() == before


def test_learning_refuses_demonstrations_longer_than_the_limit(inproc, trained, monkeypatch):
    client, studio = inproc
    before = studio.store.counts()
    monkeypatch.setattr(limits, "MAX_SAMPLES", 100)
    r = client.post("/api/models", json={"demo_ids": trained["demo_ids"]})
    assert r.status_code == 422 and r.json()["error"] == "invalid_request"
    assert "learning accepts at most 100 per demonstration" in r.json()["detail"]
    assert studio.store.counts() == before


def test_a_recording_stops_by_itself_at_the_sample_limit(inproc, monkeypatch):
    client, studio = inproc
    monkeypatch.setattr(limits, "MAX_SAMPLES", 300)  # 3 s at 100 Hz; it stops about 1 s early
    r = client.post("/api/recordings/start", json={"rate_hz": 100, "name": "forgotten"})
    assert r.status_code == 201, r.text
    demo_id = r.json()["id"]
    wait_for(lambda: client.get("/api/recordings").json(), lambda rec: not rec["recording"], 15)
    demo = wait_for(
        lambda: client.get(f"/api/demos/{demo_id}").json(),
        lambda d: d["status"] != "recording",
        10,
    )
    assert 150 <= demo["samples"] <= 300, demo
    assert demo["status"] == "incomplete"  # kept, like any recording stopped before the latch
    assert client.post("/api/recordings/stop").status_code == 409  # nothing left recording
    assert client.delete(f"/api/demos/{demo_id}").status_code == 204


def _fill(studio, lane: str, release: threading.Event) -> list:
    """Fill ``lane`` with jobs that wait for ``release`` (1 running, the rest queued)."""
    workers, waiting = studio.jobs._lanes[lane]
    jobs = [
        studio.jobs.submit(lane, lambda job: release.wait(60)) for _ in range(workers + waiting)
    ]
    wait_for(lambda: jobs[0].status, lambda s: s == "running", 10, period=0.02)
    return jobs


def _lane_threads(lane: str) -> int:
    return sum(1 for t in threading.enumerate() if t.name.startswith(f"lfd-{lane}"))


@pytest.mark.parametrize(
    ("lane", "path", "body"),
    [
        ("learn", "/api/models", "demos"),
        ("synth", "/api/demos/synthesize", {"count": 1}),
        ("experiment", "/api/experiments/vibration", "model"),
    ],
)
def test_a_full_job_lane_answers_busy_and_starts_nothing(inproc, trained, lane, path, body):
    client, studio = inproc
    if body == "demos":
        body = {"demo_ids": trained["demo_ids"], "clusters": 6, "components": 8}
    elif body == "model":
        body = {"model_id": trained["model_id"], "freqs_hz": [1.0]}
    release = threading.Event()
    try:
        jobs = _fill(studio, lane, release)
        threads = _lane_threads(lane)
        before = studio.store.counts()
        for _ in range(5):
            r = client.post(path, json=body)
            assert r.status_code == 429, r.text
            assert r.json()["error"] == "busy" and r.headers["retry-after"] == "5"
            detail = r.json()["detail"]
            assert detail.startswith(f"busy: {len(jobs)} {lane} job(s) queued or running")
            assert f"at most {len(jobs)}; retry later" in detail
        assert studio.store.counts() == before  # no model / run row, no job
        assert _lane_threads(lane) == threads  # a queue, not a thread per request
        assert sum(1 for j in studio.jobs.list(lane) if j.active) == len(jobs)
    finally:
        release.set()
    wait_for(
        lambda: [j for j in jobs if j.active],
        lambda active: not active,
        timeout=30,
        period=0.05,
        what="the held jobs to end",
    )
    assert not any(j.active for j in jobs)


def test_ids_beyond_sqlite_integers_and_tiny_rates_are_answered(inproc, trained):
    """Found by the fuzzer: ids >= 2**63 were a 500 (OverflowError binding them), and
    ``rate_hz`` near 0 divided by zero decimating the reference."""
    client, studio = inproc
    before = studio.store.counts()
    huge = 2**70
    for method, path, body in (
        ("get", f"/api/demos/{huge}", None),
        ("delete", f"/api/demos/{huge}", None),
        ("get", f"/api/models/{huge}", None),
        ("get", f"/api/runs/{-huge}", None),
        ("get", f"/api/sessions/{huge}", None),
        ("post", "/api/runs", {"model_id": huge}),
        ("post", "/api/models", {"demo_ids": [huge, huge + 1]}),
    ):
        r = client.request(method, path, json=body)
        assert r.status_code == 404 and r.json()["error"] == "not_found", (path, r.text)
    for rate in (5e-324, 1e-300, 1e-6):
        r = client.get(f"/api/models/{trained['model_id']}", params={"rate_hz": rate})
        assert r.status_code == 200, r.text
        assert r.json()["reference"]["samples"] == 2  # the first and the last sample
    assert studio.store.counts() == before
