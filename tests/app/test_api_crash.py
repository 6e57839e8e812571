"""SIGKILL: a server killed mid-recording or mid-run restarts with nothing lost or left dangling.

A recording streams a chunk to the store every 0.5 s: after the kill the
next start assembles the chunks into a demonstration marked incomplete
(``recovered``). A run executing when the process dies is marked
``interrupted`` (with an event saying so) at the next start.
"""

from __future__ import annotations

import time

import numpy as np

from tests.app.conftest import small_model, wait_samples
from tests.support import wait_for


def test_sigkill_during_recording_keeps_the_partial_demonstration(server):
    srv = server()
    http = srv.http
    demo_id = http.post("/api/recordings/start", json={"rate_hz": 100}).json()["id"]
    http.post("/api/teach/grab")
    for k in range(40):  # ~1.6 s of teaching: at least three 0.5 s chunks reach the store
        http.post("/api/teach/move", json={"handle": [0.0005 * k, 0.0, -0.0005 * k]})
        time.sleep(0.04)  # a hand's pace: the teaching is the real time being recorded
    recording = http.get("/api/state").json()["recording"]
    assert recording["demo_id"] == demo_id and recording["samples"] > 100
    srv.kill()

    srv2 = server(srv.data_dir)
    http2 = srv2.http
    health = http2.get("/api/health").json()
    assert health["store"]["recovered"]["demonstrations"] == [demo_id]
    demo = http2.get(f"/api/demos/{demo_id}").json()
    assert demo["status"] == "incomplete" and demo["recovered"] and not demo["complete"]
    assert demo["samples"] >= 100  # the chunks written before the kill
    data = http2.get(f"/api/demos/{demo_id}/data", params={"format": "json"}).json()
    t = np.array(data["arrays"]["t"])
    assert t.shape[0] == demo["samples"] and np.all(np.diff(t) > 0)
    assert data["metadata"]["complete"] is False
    # The studio is usable again at once: a new recording can start.
    assert http2.post("/api/recordings/start", json={}).status_code == 201
    wait_samples(http2)  # a demonstration needs at least 2 samples (10 ms apart at 100 Hz)
    assert http2.post("/api/recordings/stop").status_code == 200


def test_sigkill_during_a_run_marks_it_interrupted(server):
    srv = server()
    http = srv.http
    demo_ids, model_id = small_model(http, seed=3)
    run = http.post(
        "/api/runs",
        json={
            "model_id": model_id,
            "disturbance": {"kind": "vibration", "amplitude_mm": 1.0, "frequency_hz": 1.0},
        },
    ).json()
    wait_for(
        lambda: http.get(f"/api/runs/{run['id']}", params={"traces": "false"}).json(),
        lambda r: r["status"] == "running" and r["progress"] > 0.05,
        timeout=30,
    )
    srv.kill()

    srv2 = server(srv.data_dir)
    http2 = srv2.http
    assert http2.get("/api/health").json()["store"]["recovered"]["runs"] == [run["id"]]
    after = http2.get(f"/api/runs/{run['id']}").json()
    assert after["status"] == "interrupted" and not after["active"]
    assert after["events"][-1]["kind"] == "interrupted"
    assert after["events"][-1]["data"]["previous_status"] == "running"
    # Nothing is stuck: a new run can execute now.
    again = http2.post("/api/runs", json={"model_id": model_id, "realtime": False})
    assert again.status_code == 202, again.text
    assert wait_for(
        lambda: http2.get(f"/api/runs/{again.json()['id']}", params={"traces": "false"}).json(),
        lambda r: not r["active"],
    )["status"] in ("succeeded", "failed", "stopped")

    # A learning job killed half-way is marked interrupted at the next start.
    learning = http2.post("/api/models", json={"demo_ids": demo_ids, "wait": False})
    assert learning.status_code == 202 and learning.json()["status"] == "learning"
    srv2.kill()
    srv3 = server(srv.data_dir)
    health = srv3.http.get("/api/health").json()
    assert health["store"]["recovered"]["models"] == [learning.json()["id"]]
    model_b = srv3.http.get(f"/api/models/{learning.json()['id']}").json()
    assert model_b["status"] == "interrupted" and "learn it again" in model_b["error"]


def test_sigterm_ends_a_recording_and_a_run_cleanly(server):
    """Ctrl-C / SIGTERM is no crash: the recording is kept as it was (not "recovered"),
    the executing run ends "stopped" with an event saying why, the exit code is 0."""
    srv = server()
    http = srv.http
    demo_id = http.post("/api/recordings/start", json={}).json()["id"]
    wait_samples(http, 80, timeout=30)  # 0.8 s of it at 100 Hz
    assert srv.terminate() == 0

    srv = server(srv.data_dir)
    http = srv.http
    demo = http.get(f"/api/demos/{demo_id}").json()
    assert demo["status"] == "incomplete" and not demo["recovered"] and demo["samples"] >= 50
    _, model_id = small_model(http, seed=5)
    run_id = http.post("/api/runs", json={"model_id": model_id}).json()["id"]

    def run_time() -> float:  # the live run's cell time [s]; -1 before it starts
        run = http.get("/api/state").json()["run"]
        return -1.0 if run is None else float(run["time"])

    started = wait_for(run_time, lambda t: t >= 0.0, timeout=30, what="the run to start")
    wait_for(run_time, lambda t: t >= started + 1.0, timeout=30, what="1 s of the run")
    assert srv.terminate() == 0

    srv = server(srv.data_dir)
    run = srv.http.get(f"/api/runs/{run_id}").json()
    assert run["status"] == "stopped" and run["outcome"]["reason"].startswith("the studio was")
    assert run["events"][-1]["kind"] == "aborted"
    assert run["traces"] and len(run["traces"]["t"]) > 10
    assert srv.http.get("/api/health").json()["store"]["recovered"]["runs"] == []
