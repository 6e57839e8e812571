"""Bad input gets the documented 4xx with a useful detail, and the store is unchanged.

Over the in-process app (real simulation thread, real SQLite, real viser).
Every case checks the status, the ``error`` code, words of the ``detail``
and that no table of the store gained or lost a row.
"""

from __future__ import annotations

import json

import pytest

from tests.app.conftest import make_client, wait_run, wait_samples

JSON = {"content-type": "application/json"}

# (method, path, body (dict or raw bytes), status, error code, words in the detail)
# fmt: off
CASES = [
    ("post", "/api/teach/move", b'{"handle": [0, 0,', 400, "malformed_json", ["not valid JSON"]),
    ("post", "/api/models", b"[1, 2", 400, "malformed_json", ["JSON"]),
    ("post", "/api/teach/move", b'{"handle": [NaN, 0, 0]}', 422, "invalid_request", ["finite"]),
    ("post", "/api/teach/grab", b'{"handle": [0, Infinity, 0]}', 422, "invalid_request",
     ["finite"]),
    ("post", "/api/teach/move", b'{"handle": [1e999, 0, 0]}', 422, "invalid_request", ["finite"]),
    ("post", "/api/teach/move", {"handle": [0, 0]}, 422, "invalid_request", ["handle"]),
    ("post", "/api/teach/move", {"handle": "here"}, 422, "invalid_request", ["handle"]),
    ("post", "/api/teach/move", {"handle": [0, 0, 0], "speed": 1}, 422, "invalid_request",
     ["speed", "not permitted"]),
    ("put", "/api/teach/scale", {"scale": "fast"}, 422, "invalid_request", ["scale", "number"]),
    ("put", "/api/teach/scale", {"scale": 0.01}, 422, "invalid_request", ["scale", "0.05"]),
    ("put", "/api/teach/scale", {"scale": 10}, 422, "invalid_request", ["scale", "5"]),
    ("put", "/api/teach/scale", b'{"scale": NaN}', 422, "invalid_request", ["finite"]),
    ("post", "/api/models", {"demo_ids": [1]}, 422, "invalid_request", ["demo_ids", "at least 2"]),
    ("post", "/api/models", {"demo_ids": "1,2"}, 422, "invalid_request", ["demo_ids"]),
    ("post", "/api/models", {"demo_ids": [1, 2], "components": 0}, 422, "invalid_request",
     ["components", "greater than or equal to 1"]),
    ("post", "/api/models", {"demo_ids": [1, 2], "components": 65}, 422, "invalid_request",
     ["components", "64"]),
    ("post", "/api/models", {"demo_ids": [1, 2], "clusters": 0}, 422, "invalid_request",
     ["clusters"]),
    ("post", "/api/models", {"demo_ids": [1, 2], "clusters": 51}, 422, "invalid_request",
     ["clusters", "50"]),
    ("post", "/api/models", {"demo_ids": [9998, 9999]}, 404, "not_found", ["9998"]),
    ("post", "/api/runs", {"model_id": 9999}, 404, "not_found", ["model", "9999"]),
    ("post", "/api/runs", {"model_id": "x"}, 422, "invalid_request", ["model_id"]),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "vibration",
     "amplitude_mm": 1, "frequency_hz": 6}}, 422, "invalid_request", ["frequency_hz", "5"]),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "vibration",
     "amplitude_mm": 6, "frequency_hz": 1}}, 422, "invalid_request", ["amplitude_mm", "5"]),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "vibration",
     "amplitude_mm": 0, "frequency_hz": 1}}, 422, "invalid_request", ["amplitude_mm in (0, 5]"]),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "quake"}}, 422,
     "invalid_request", ["kind", "vibration"]),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "shift", "shift_mm": 11}},
     422, "invalid_request", ["shift_mm"]),
    ("post", "/api/experiments/vibration", {"model_id": 1, "freqs_hz": [0.5, 9]}, 422,
     "invalid_request", ["freqs_hz"]),
    ("post", "/api/experiments/vibration", {"model_id": 1, "amplitude_mm": -1}, 422,
     "invalid_request", ["amplitude_mm"]),
    ("post", "/api/demos/synthesize", {"count": 0}, 422, "invalid_request", ["count"]),
    ("post", "/api/demos/synthesize", {"count": 21}, 422, "invalid_request", ["count", "20"]),
    ("post", "/api/demos/synthesize", {"count": 2.5}, 422, "invalid_request", ["count"]),
    ("post", "/api/demos/synthesize", {"session": "nope"}, 404, "not_found",
     ["nope", "POST /api/sessions"]),
    ("post", "/api/recordings/start", {"rate_hz": 10}, 422, "invalid_request", ["rate_hz", "50"]),
    ("post", "/api/recordings/stop", None, 409, "conflict", ["nothing is being recorded"]),
    ("post", "/api/teach/move", {"handle": [0, 0, 0]}, 409, "handle_not_held", ["grab"]),
    ("post", "/api/sessions", {"name": ""}, 422, "invalid_request", ["name"]),
    ("post", "/api/sessions", {"name": "sample"}, 409, "already_exists", ["sample"]),
    ("get", "/api/demos/9999", None, 404, "not_found", ["demonstration", "9999"]),
    ("get", "/api/demos/abc", None, 422, "invalid_request", ["demo_id", "integer"]),
    ("get", "/api/demos/9999/data", None, 404, "not_found", ["9999"]),
    ("get", "/api/demos/1/data?format=xlsx", None, 422, "invalid_request", ["format", "csv"]),
    ("get", "/api/demos?session=nope", None, 404, "not_found", ["nope"]),
    ("delete", "/api/demos/9999", None, 404, "not_found", ["9999"]),
    ("get", "/api/models/9999", None, 404, "not_found", ["model", "9999"]),
    ("get", "/api/runs/9999", None, 404, "not_found", ["run", "9999"]),
    ("post", "/api/runs/9999/stop", None, 404, "not_found", ["9999"]),
    ("get", "/api/jobs/9999", None, 404, "not_found", ["job"]),
    ("get", "/api/nowhere", None, 404, "not_found", ["Not Found"]),
    ("delete", "/api/state", None, 405, "method_not_allowed", ["Method Not Allowed"]),
]
# fmt: on


def _send(client, method, path, body):
    if body is None:
        return client.request(method, path)
    if isinstance(body, bytes):
        return client.request(method, path, content=body, headers=JSON)
    return client.request(method, path, json=body)


@pytest.mark.parametrize(
    ("method", "path", "body", "status", "code", "words"),
    CASES,
    ids=[f"{c[0]} {c[1]} {c[3]} {i}" for i, c in enumerate(CASES)],
)
def test_bad_input_is_refused_with_a_useful_detail(inproc, method, path, body, status, code, words):
    client, studio = inproc
    before = studio.store.counts()
    r = _send(client, method, path, body)
    assert r.status_code == status, r.text
    payload = r.json()
    assert set(payload) == {"error", "detail"}
    assert payload["error"] == code, payload
    for word in words:
        assert word in payload["detail"], payload
    assert studio.store.counts() == before


def test_learning_from_demonstrations_it_cannot_use(inproc, trained):
    client, studio = inproc
    before = studio.store.counts()
    one = trained["demo_ids"][:1]
    r = client.post("/api/models", json={"demo_ids": one * 2})
    assert r.status_code == 422 and "distinct" in r.json()["detail"]
    r = client.post("/api/models", json={"demo_ids": one})
    assert r.status_code == 422 and "at least 2" in r.json()["detail"]
    assert studio.store.counts() == before


def test_oversized_and_unreadable_uploads(inproc):
    client, studio = inproc
    before = studio.store.counts()
    big = json.dumps({"handle": [0, 0, 0], "pad": "x" * (2 * 1024 * 1024)}).encode()
    r = client.post("/api/teach/move", content=big, headers=JSON)
    assert r.status_code == 413 and r.json()["error"] == "payload_too_large"
    assert "at most" in r.json()["detail"]
    r = client.post("/api/demos", content=b"a,b\n1,2\n", headers={"content-type": "text/plain"})
    assert r.status_code == 415 and "text/csv" in r.json()["detail"]
    r = client.post(
        "/api/demos", content=b"not a zip", headers={"content-type": "application/octet-stream"}
    )
    assert r.status_code == 422 and r.json()["error"] == "invalid_demonstration"
    r = client.post("/api/demos", content=b"{oops", headers=JSON)
    assert r.status_code == 400 and r.json()["error"] == "malformed_json"
    partial = {"arrays": {"t": [0.0, 0.01]}, "metadata": {"rate": 100.0}}
    r = client.post("/api/demos", content=json.dumps(partial).encode(), headers=JSON)
    assert r.status_code == 422 and "missing arrays" in r.json()["detail"]
    r = client.post("/api/demos", content=b"t,x\n0,1\n", headers={"content-type": "text/csv"})
    assert r.status_code == 422 and "header" in r.json()["detail"]
    assert studio.store.counts() == before


def test_executing_while_a_run_is_active_is_a_conflict(inproc, trained):
    client, studio = inproc
    model_id = trained["model_id"]
    r = client.post("/api/runs", json={"model_id": model_id})
    assert r.status_code == 202, r.text
    run_id = r.json()["id"]
    try:
        before = studio.store.counts()
        for body in ({"model_id": model_id}, {"model_id": model_id, "realtime": False}):
            r = client.post("/api/runs", json=body)
            assert r.status_code == 409 and r.json()["error"] == "conflict"
            assert f"run {run_id} is active" in r.json()["detail"]
        r = client.post("/api/recordings/start", json={})
        assert r.status_code == 409 and "run" in r.json()["detail"]
        r = client.post("/api/teach/grab")
        assert r.status_code == 409 and f"/api/runs/{run_id}/stop" in r.json()["detail"]
        r = client.post("/api/teach/reset")
        assert r.status_code == 409
        assert studio.store.counts() == before
    finally:
        assert client.post(f"/api/runs/{run_id}/stop").status_code == 202
    run = wait_run(client, run_id, timeout=60)
    assert run["status"] == "stopped"
    assert [e["kind"] for e in run["events"]][-1] == "backed_off"
    r = client.post(f"/api/runs/{run_id}/stop")
    assert r.status_code == 409 and "stopped" in r.json()["detail"]


def test_recording_conflicts(inproc):
    client, studio = inproc
    before = studio.store.counts()
    assert client.post("/api/recordings/start", json={}).status_code == 201
    during = studio.store.counts()
    r = client.post("/api/recordings/start", json={})
    assert r.status_code == 409 and "being recorded" in r.json()["detail"]
    demo_id = client.get("/api/recordings").json()["demo_id"]
    r = client.delete(f"/api/demos/{demo_id}")
    assert r.status_code == 409 and "being recorded" in r.json()["detail"]
    assert studio.store.counts() == during
    wait_samples(client)
    assert client.post("/api/recordings/stop").status_code == 200
    assert client.delete(f"/api/demos/{demo_id}").status_code == 204
    assert studio.store.counts() == before


def test_unsafe_reference_is_refused_unless_forced(inproc, trained):
    """Demonstrations that went 3 mm to the side of the jack: the learned reference runs
    the plug through the jack's wall, so the dry run refuses it."""
    client, studio = inproc
    ids = []
    for demo_id in trained["demo_ids"]:
        data = client.get(f"/api/demos/{demo_id}/data", params={"format": "json"}).json()
        data["arrays"]["position"] = [[x + 0.003, y, z] for x, y, z in data["arrays"]["position"]]
        r = client.post("/api/demos", json=data, params={"name": "through the wall"})
        assert r.status_code == 201, r.text
        ids.append(r.json()["id"])
    learn = {"demo_ids": ids, "clusters": 6, "components": 8}
    r = client.post("/api/models", json=learn, params={"wait": "true"})
    assert r.status_code == 201, r.text
    model = r.json()
    assert model["dry_run"]["safe"] is False and model["dry_run"]["reasons"]
    before = studio.store.counts()
    r = client.post("/api/runs", json={"model_id": model["id"]})
    assert r.status_code == 422 and r.json()["error"] == "unsafe_reference"
    assert "penetrate" in r.json()["detail"] and "force: true" in r.json()["detail"]
    assert studio.store.counts() == before


def test_token_required_for_changes_off_loopback(tmp_path):
    from app.server import create_app
    from app.settings import Settings

    app = create_app(
        Settings(data_dir=tmp_path, port=0, viser_port=0, sample=False, token="s3cret")
    )
    with make_client(app) as client:
        assert client.get("/api/health").status_code == 200
        r = client.post("/api/sessions", json={"name": "x"})
        assert r.status_code == 401 and r.json()["error"] == "unauthorized"
        assert "Authorization: Bearer" in r.json()["detail"]
        ok = client.post(
            "/api/sessions", json={"name": "x"}, headers={"Authorization": "Bearer s3cret"}
        )
        assert ok.status_code == 201
