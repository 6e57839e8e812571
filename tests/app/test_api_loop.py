"""The whole loop through REST alone, against a real ``lfd-studio serve`` process.

Teach with grab / move / release while recording, synthesise six scripted
demonstrations (the scripted demonstrator drives the same haptic path),
learn, execute in the live cell under 1 mm 1 Hz fixture vibration until the
run succeeds; then stop the server with SIGTERM, start it again on the same
store, and find everything as it was.
"""

from __future__ import annotations

import time

import numpy as np

from tests.app.conftest import wait_job, wait_run
from tests.support import wait_for


def _teach_and_record(http) -> dict:
    r = http.post("/api/recordings/start", json={"session": "loop", "name": "by hand"})
    assert r.status_code == 201, r.text
    demo_id = r.json()["id"]
    assert http.get("/api/state").json()["mode"] == "recording"
    assert http.put("/api/teach/scale", json={"scale": 0.5}).json()["scale"] == 0.5
    start = np.array(http.post("/api/teach/grab", json={"handle": [0, 0, 0]}).json()["target"])
    for k in range(1, 31):  # 3 cm of handle travel down = 15 mm of target at scale 0.5
        r = http.post("/api/teach/move", json={"handle": [0.0, 0.0, -0.001 * k]})
        assert r.status_code == 200, r.text
        assert r.json()["handle_to_target_ticks"] <= 2
        time.sleep(0.03)  # a hand's pace: the moves are the recording's real time
    target = np.array(r.json()["target"])
    np.testing.assert_allclose(target - start, [0.0, 0.0, -0.015], atol=1e-9)
    assert http.post("/api/teach/release").json()["held"] is False
    wait_for(  # the arm followed
        lambda: http.get("/api/state").json()["tcp_position"],
        lambda tcp: abs(tcp[2] - target[2]) < 0.002,
        timeout=10,
        period=0.05,
        what="the TCP within 2 mm of the target",
    )
    r = http.post("/api/recordings/stop")
    assert r.status_code == 200, r.text
    demo = r.json()
    assert demo["id"] == demo_id and demo["status"] == "incomplete"  # never inserted
    assert demo["samples"] >= 100 and demo["source"] == "rest"
    return demo


def test_full_loop_through_rest_and_restart(server, tmp_path):
    srv = server()
    http = srv.http
    assert http.get("/api/health").json()["status"] == "ok"
    assert srv.viser_url.startswith("http://")
    assert http.post("/api/sessions", json={"name": "loop"}).status_code == 201

    taught = _teach_and_record(http)

    job = http.post("/api/demos/synthesize", json={"session": "loop", "count": 6, "seed": 0})
    assert job.status_code == 202, job.text
    demo_ids = wait_job(http, job.json()["id"], timeout=180)["result"]["demo_ids"]
    assert len(demo_ids) == 6
    demos = http.get("/api/demos", params={"session": "loop"}).json()
    assert {d["id"] for d in demos} == {taught["id"], *demo_ids}
    assert all(d["complete"] and d["success"] for d in demos if d["id"] in demo_ids)

    learn = {"demo_ids": demo_ids, "clusters": 10, "components": 12}
    r = http.post("/api/models", json=learn, params={"wait": "true"})
    assert r.status_code == 201, r.text
    model = r.json()
    assert model["status"] == "ready" and model["dry_run"]["safe"]
    ref = model["reference"]
    n = ref["samples"]
    assert np.shape(ref["position"]) == (n, 3) and np.shape(ref["position_cov"]) == (n, 3, 3)
    assert np.shape(ref["force"]) == (n, 3)
    assert "mean_rms_position_error_m" in model["quality"]

    r = http.post(
        "/api/runs",
        json={
            "model_id": model["id"],
            "disturbance": {"kind": "vibration", "amplitude_mm": 1.0, "frequency_hz": 1.0},
        },
    )
    assert r.status_code == 202, r.text
    run_id = r.json()["id"]
    live = http.get("/api/state").json()
    assert live["mode"] == "running" and live["run"]["run_id"] == run_id
    run = wait_run(http, run_id, timeout=120)
    assert run["status"] == "succeeded", run["outcome"]
    assert run["outcome"]["latch"] and run["outcome"]["classification"] == "vibration"
    kinds = [e["kind"] for e in run["events"]]
    assert kinds[0] == "disturbance" and kinds[-1] == "success"
    full = http.get(f"/api/runs/{run_id}", params={"stride": 10}).json()
    assert len(full["traces"]["t"]) > 50 and np.shape(full["traces"]["force"])[1] == 3

    before = {
        "sessions": http.get("/api/sessions").json(),
        "demos": http.get("/api/demos").json(),
        "model": http.get(f"/api/models/{model['id']}").json(),
        "run": http.get(f"/api/runs/{run_id}").json(),
        "demo_npz": http.get(f"/api/demos/{demo_ids[0]}/data", params={"format": "npz"}).content,
    }
    assert srv.terminate() == 0
    assert "LfD Studio stopped." in srv.log()

    srv2 = server(srv.data_dir)
    http2 = srv2.http
    assert http2.get("/api/sessions").json() == before["sessions"]
    assert http2.get("/api/demos").json() == before["demos"]
    assert http2.get(f"/api/models/{model['id']}").json() == before["model"]
    after_run = http2.get(f"/api/runs/{run_id}").json()
    assert after_run == before["run"]
    npz = http2.get(f"/api/demos/{demo_ids[0]}/data", params={"format": "npz"}).content
    assert npz == before["demo_npz"]
    health = http2.get("/api/health").json()
    assert health["store"]["recovered"] == {
        "demonstrations": [],
        "discarded": [],
        "models": [],
        "runs": [],
        "sweeps": [],
    }
