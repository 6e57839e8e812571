"""The API says exactly what it takes: 405 with ``Allow``, strict JSON types, every
enforced rule in the schema, an all-default body that may be left out, and a
recording too short to keep answered (422) and discarded.

Over the in-process app (real simulation thread, real SQLite, real viser).
"""

from __future__ import annotations

import threading
from typing import Any

import pytest

from tests.app.conftest import make_client, wait_samples
from tests.support import wait_for


def _error(r: Any, status: int, code: str) -> str:
    assert r.status_code == status, r.text
    payload = r.json()
    assert set(payload) == {"error", "detail"}, payload
    assert payload["error"] == code, payload
    return payload["detail"]


# (method, path, the Allow it must carry)
NOT_ALLOWED = [
    ("TRACE", "/api/demos", "GET, POST"),
    ("PUT", "/api/demos", "GET, POST"),
    ("PUT", "/api/demos/1", "GET, DELETE"),
    ("GET", "/api/demos/synthesize", "POST"),
    ("GET", "/api/experiments/vibration", "POST"),
    ("DELETE", "/api/state", "GET"),
    ("OPTIONS", "/api/models", "GET, POST"),
    ("GET", "/api/recordings/stop", "POST"),
    ("PATCH", "/api/teach/scale", "PUT"),
]


@pytest.mark.parametrize(("method", "path", "allow"), NOT_ALLOWED)
def test_every_405_names_every_method_of_the_path(inproc, method, path, allow):
    client, studio = inproc
    before = studio.store.counts()
    r = client.request(method, path)
    detail = _error(r, 405, "method_not_allowed")
    assert r.headers["allow"] == allow
    assert "Method Not Allowed" in detail and allow in detail and method in detail
    assert studio.store.counts() == before


def test_an_id_that_is_no_integer_is_still_a_422(inproc):
    client, _ = inproc
    detail = _error(client.get("/api/demos/abc"), 422, "invalid_request")
    assert "demo_id" in detail and "integer" in detail
    _error(client.get("/api/experiments/abc"), 422, "invalid_request")
    _error(client.get("/api/demos/synthesize/data"), 422, "invalid_request")


def test_without_the_token_an_unknown_method_is_405_and_a_change_401(tmp_path):
    from app.server import create_app
    from app.settings import Settings

    app = create_app(
        Settings(data_dir=tmp_path, port=0, viser_port=0, sample=False, token="s3cret", viser=False)
    )
    with make_client(app) as client:
        r = client.request("TRACE", "/api/sessions")
        _error(r, 405, "method_not_allowed")
        assert r.headers["allow"] == "GET, POST"
        r = client.delete("/api/sessions")
        _error(r, 405, "method_not_allowed")
        r = client.post("/api/sessions", json={"name": "x"})
        _error(r, 401, "unauthorized")
        assert r.headers["www-authenticate"] == "Bearer"
        r = client.post("/api/nowhere", json={})
        _error(r, 401, "unauthorized")  # an unknown path: nothing learned without the token


# (method, path, body, the field the detail names)
NOT_A_NUMBER = [
    ("put", "/api/teach/scale", {"scale": True}, "scale"),
    ("put", "/api/teach/scale", {"scale": False}, "scale"),
    ("put", "/api/teach/scale", {"scale": "1"}, "scale"),
    ("post", "/api/teach/move", {"handle": [0, 0, False]}, "handle.2"),
    ("post", "/api/teach/grab", {"handle": ["0.5", 0, 0.2]}, "handle.0"),
    ("post", "/api/demos/synthesize", {"seed": False}, "seed"),
    ("post", "/api/demos/synthesize", {"count": "2"}, "count"),
    ("post", "/api/demos/synthesize", {"rate_hz": True}, "rate_hz"),
    ("post", "/api/recordings/start", {"rate_hz": "100"}, "rate_hz"),
    ("post", "/api/models", {"demo_ids": [True, 2]}, "demo_ids.0"),
    ("post", "/api/models", {"demo_ids": [1, 2], "wait": 1}, "wait"),
    ("post", "/api/models", {"demo_ids": [1, 2], "clusters": True}, "clusters"),
    ("post", "/api/runs", {"model_id": True}, "model_id"),
    ("post", "/api/runs", {"model_id": 1, "realtime": "false"}, "realtime"),
    ("post", "/api/runs", {"model_id": 1, "force_limit_n": True}, "force_limit_n"),
    ("post", "/api/runs", {"model_id": 1, "disturbance": {"kind": "shift", "shift_mm": True}},
     "disturbance.shift_mm"),
    ("post", "/api/experiments/vibration", {"model_id": 1, "freqs_hz": [True]}, "freqs_hz.0"),
]  # fmt: skip


@pytest.mark.parametrize(("method", "path", "body", "field"), NOT_A_NUMBER)
def test_a_boolean_or_a_string_is_not_a_number(inproc, method, path, body, field):
    client, studio = inproc
    before = studio.store.counts()
    detail = _error(client.request(method, path, json=body), 422, "invalid_request")
    assert field in detail, detail
    assert studio.store.counts() == before


def test_an_integer_is_a_number(inproc):
    client, _ = inproc
    try:
        r = client.put("/api/teach/scale", json={"scale": 2})
        assert r.status_code == 200, r.text
        assert r.json()["scale"] == 2.0
        r = client.post("/api/teach/grab", json={"handle": [0, 0, 0]})
        assert r.status_code == 200, r.text
    finally:
        client.post("/api/teach/release")
        client.put("/api/teach/scale", json={"scale": 1.0})


def test_an_empty_body_is_the_defaults(inproc):
    client, studio = inproc
    for body in (None, {}):
        r = client.post("/api/recordings/start", json=body)
        assert r.status_code == 201, r.text
        demo = r.json()
        assert demo["status"] == "recording" and demo["source"] == "rest"
        assert demo["rate"] == 100.0
        assert demo["session_id"] == studio.store.sessions.by_name("sample")["id"]
        wait_samples(client)
        r = client.post("/api/recordings/stop")
        assert r.status_code == 200, r.text
        assert client.delete(f"/api/demos/{demo['id']}").status_code == 204
    paths = client.get("/openapi.json").json()["paths"]
    for path in ("/api/recordings/start", "/api/demos/synthesize", "/api/teach/grab"):
        assert not paths[path]["post"]["requestBody"].get("required", False), path


def test_the_enforced_rules_are_in_the_schema(inproc, trained):
    client, studio = inproc
    doc = client.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    assert schemas["LearnIn"]["properties"]["demo_ids"]["uniqueItems"] is True
    kinds = {v["title"]: v for v in schemas["DisturbanceIn"]["anyOf"]}
    assert kinds["shift"]["required"] == ["kind", "shift_mm"]
    assert kinds["shift"]["properties"]["shift_mm"] == {"not": {"const": 0}}
    assert set(kinds["vibration"]["required"]) == {"kind", "amplitude_mm", "frequency_hz"}
    body = doc["paths"]["/api/demos"]["post"]["requestBody"]["content"]["application/json"]
    arrays = body["schema"]["properties"]["arrays"]
    assert body["schema"]["required"] == ["arrays"]
    assert set(arrays["required"]) == {
        "t", "position", "orientation", "force", "torque", "handle", "fixture", "depth", "latch"
    }  # fmt: skip
    assert arrays["properties"]["orientation"]["items"]["minItems"] == 4
    assert "same number of samples" in arrays["description"]
    stop = doc["paths"]["/api/recordings/stop"]["post"]
    assert "422" in stop["responses"] and "recording_too_short" in stop["description"]
    # ... and what the schema says is what is enforced.
    before = studio.store.counts()
    model_id, one = trained["model_id"], trained["demo_ids"][0]
    detail = _error(client.post("/api/models", json={"demo_ids": [one, one]}), 422,
                    "invalid_request")  # fmt: skip
    assert "distinct" in detail
    shift = {"model_id": model_id, "disturbance": {"kind": "shift", "shift_mm": 0}}
    assert "non-zero shift_mm" in _error(client.post("/api/runs", json=shift), 422,
                                         "invalid_request")  # fmt: skip
    vib = {"model_id": model_id, "disturbance": {"kind": "vibration", "amplitude_mm": 1}}
    _error(client.post("/api/runs", json=vib), 422, "invalid_request")
    assert studio.store.counts() == before


class Hold:
    """A command that holds the simulation thread (no tick, no other command) until
    :meth:`release`; queued behind whatever commands are queued already."""

    def __init__(self, sim: Any) -> None:
        self.entered, self.gate = threading.Event(), threading.Event()

        def held() -> None:
            self.entered.set()
            self.gate.wait(20)

        self.thread = threading.Thread(target=sim.call, args=(held, 30.0), daemon=True)
        self.thread.start()

    def release(self) -> None:
        self.gate.set()
        self.thread.join(10)


def _queued(studio: Any, n: int) -> None:
    """Wait until ``n`` commands wait in the simulation thread's queue (behind a hold)."""
    wait_for(
        studio.sim._queue.qsize,
        lambda size: size >= n,
        timeout=10,
        period=0.01,
        what=f"{n} command(s) queued for the simulation thread",
    )


def test_a_recording_stopped_before_two_samples_is_discarded(inproc):
    """The simulation thread is held around each command of the start and of the stop,
    so no tick falls between the start (the first sample) and the stop: the recording
    has 1 sample, fewer than a demonstration needs."""
    client, studio = inproc
    before = studio.store.counts()
    replies: dict[str, Any] = {}

    def send(name: str, path: str) -> threading.Thread:
        t = threading.Thread(target=lambda: replies.__setitem__(name, client.post(path)))
        t.start()
        return t

    first = Hold(studio.sim)
    assert first.entered.wait(10), "the simulation thread did not take the command"
    starter = send("start", "/api/recordings/start")  # queues "is it idle?"
    _queued(studio, 1)
    second = Hold(studio.sim)  # ... behind it
    first.release()
    assert second.entered.wait(10)
    _queued(studio, 1)  # the start queues "start recording" behind the second hold
    third = Hold(studio.sim)
    _queued(studio, 2)
    second.release()  # "start recording" runs, then the third hold: no tick
    assert third.entered.wait(10)
    starter.join(10)
    assert replies["start"].status_code == 201, replies["start"].text
    demo_id = replies["start"].json()["id"]
    stopper = send("stop", "/api/recordings/stop")
    _queued(studio, 1)  # the stop is queued behind the third hold
    third.release()
    stopper.join(10)
    detail = _error(replies["stop"], 422, "recording_too_short")
    assert "a demonstration needs at least 2" in detail and "discarded" in detail
    assert f"demonstration {demo_id}" in detail
    assert studio.sim.recording_id is None
    # Nothing is kept: no row, so the summary and the export answer 404.
    _error(client.get(f"/api/demos/{demo_id}"), 404, "not_found")
    for fmt in ("json", "csv", "npz"):
        r = client.get(f"/api/demos/{demo_id}/data", params={"format": fmt})
        _error(r, 404, "not_found")
    assert studio.store.counts() == before
    # The studio records again at once.
    assert client.post("/api/recordings/start", json={}).status_code == 201
    wait_samples(client)
    r = client.post("/api/recordings/stop")
    assert r.status_code == 200, r.text
    assert client.delete(f"/api/demos/{r.json()['id']}").status_code == 204


def test_a_read_refused_for_the_rows_state_is_documented(inproc):
    """The file of a demonstration being recorded is a 409, and the schema says so."""
    client, _ = inproc
    paths = client.get("/openapi.json").json()["paths"]
    for path in ("/api/demos/{demo_id}/data", "/api/models/{model_id}/data"):
        assert "409" in paths[path]["get"]["responses"], path
    r = client.post("/api/recordings/start", json={})
    assert r.status_code == 201, r.text
    demo_id = r.json()["id"]
    try:
        r = client.get(f"/api/demos/{demo_id}/data")
        assert _error(r, 409, "invalid_record").startswith(f"demonstration {demo_id}")
    finally:
        wait_samples(client)
        assert client.post("/api/recordings/stop").status_code == 200
    assert client.delete(f"/api/demos/{demo_id}").status_code == 204
