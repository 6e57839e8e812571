"""The live studio: health, the state snapshot, teaching through the haptic path, viser,
background jobs, experiments and the first-start sample session.

Over in-process apps (real simulation thread, real SQLite, real viser on an
ephemeral port, a real websocket client for viser).
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from tests.app.conftest import make_client, wait_job, wait_run
from tests.support import wait_for


def test_health_docs_and_openapi(inproc):
    client, _ = inproc
    health = client.get("/api/health").json()
    assert health["status"] == "ok" and health["sim"]["alive"]
    assert health["store"]["schema_version"] >= 1
    assert health["urls"]["viser"].startswith("http://127.0.0.1:")
    assert client.get("/docs").status_code == 200
    paths = client.get("/openapi.json").json()["paths"]
    for path in (
        "/api/health",
        "/api/state",
        "/api/teach/grab",
        "/api/teach/move",
        "/api/teach/release",
        "/api/teach/scale",
        "/api/recordings/start",
        "/api/recordings/stop",
        "/api/demos",
        "/api/demos/{demo_id}",
        "/api/demos/{demo_id}/data",
        "/api/demos/synthesize",
        "/api/models",
        "/api/models/{model_id}",
        "/api/runs",
        "/api/runs/{run_id}",
        "/api/runs/{run_id}/stop",
        "/api/experiments/vibration",
        "/api/sessions",
    ):
        assert path in paths, path
    scale = client.get("/openapi.json").json()["components"]["schemas"]["ScaleIn"]
    assert "[0.05, 5.0]" in scale["properties"]["scale"]["description"]


def test_state_is_published_at_100_hz_in_real_time(inproc):
    client, _ = inproc
    first = client.get("/api/state").json()
    time.sleep(1.0)  # the thing measured: a second of real time, and the ticks in it
    last = client.get("/api/state").json()
    elapsed = last["wall"] - first["wall"]
    sim = last["sim_clock"] - first["sim_clock"]
    # one snapshot per 10 ms tick of simulated time, however loaded the machine is
    assert last["tick"] - first["tick"] == pytest.approx(sim / 0.01, abs=1)
    # paced by the wall clock, never ahead of it; the suite's own load on the 2 cores can
    # slow it (0.72 seen once): the real-time figure is `bench serve`'s (goal >= 0.99)
    assert 0.5 <= sim / elapsed <= 1.15
    for key in ("tcp_position", "target", "force", "torque"):
        assert len(last[key]) == 3 and all(np.isfinite(last[key]))
    assert len(last["tcp_quat"]) == 4
    assert last["mode"] in ("idle", "teaching") and last["force_level"] == "ok"


def test_teaching_moves_the_target_through_the_haptic_mapping(inproc):
    client, studio = inproc
    assert client.post("/api/teach/reset").status_code == 200
    assert client.put("/api/teach/scale", json={"scale": 0.2}).status_code == 200
    r = client.post("/api/teach/grab", json={"handle": [1.0, 2.0, 3.0]})
    assert r.json()["held"] and client.get("/api/state").json()["mode"] == "teaching"
    anchor = np.array(r.json()["target"])
    for k in range(1, 11):
        r = client.post("/api/teach/move", json={"handle": [1.0 + 0.01 * k, 2.0, 3.0]})
        body = r.json()
        assert r.status_code == 200 and body["handle_to_target_ticks"] <= 2
        np.testing.assert_allclose(body["target"], anchor + [0.002 * k, 0, 0], atol=1e-12)
        assert client.get("/api/state").json()["target"] == body["target"]  # already published
        time.sleep(0.02)  # moves 20 ms apart, as a hand's: each is checked as it lands
    # A scale change while held re-anchors: no jump.
    held = np.array(client.get("/api/state").json()["target"])
    client.put("/api/teach/scale", json={"scale": 1.0})
    r = client.post("/api/teach/move", json={"handle": [1.1, 2.0, 3.01]})
    final = np.array(r.json()["target"])
    np.testing.assert_allclose(final, held + [0, 0, 0.01], atol=1e-12)
    assert client.post("/api/teach/release").json()["held"] is False
    r = client.post("/api/teach/move", json={"handle": [0.0, 0.0, 0.0]})
    assert r.status_code == 409  # released: the move does not move the robot
    assert client.get("/api/state").json()["target"] == final.tolist()
    assert client.get("/api/diagnostics").json()["sim"]["command_ticks"]["max_ticks"] <= 2
    wait_for(  # the arm followed the target
        lambda: np.array(client.get("/api/state").json()["tcp_position"]),
        lambda tcp: np.linalg.norm(tcp - final) < 0.003,
        timeout=10,
        period=0.05,
        what="the TCP within 3 mm of the target",
    )
    assert client.post("/api/teach/reset").status_code == 200
    assert studio.sim.snapshot().held is False


def test_a_viser_client_receives_the_scene(inproc):
    import viser
    import websockets

    client, studio = inproc
    port = studio.scene.port

    async def receive() -> int:
        async with websockets.connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=[f"viser-v{viser.__version__}"],  # pyright: ignore[reportArgumentType]
            max_size=None,
        ) as ws:
            count = 0
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(3.0):  # up to 20 frames in 3 s
                    while count < 20:
                        await asyncio.wait_for(ws.recv(), timeout=1.0)
                        count += 1
            return count

    frames_before = studio.scene.frames
    # in a thread of its own: a browser test before this one in the same worker leaves
    # Playwright's event loop running in this thread
    with ThreadPoolExecutor(1) as pool:
        listening = pool.submit(lambda: asyncio.run(receive()))
        # the arm moves while the client listens (an arm at rest sends no poses)
        assert client.post("/api/teach/reset").status_code == 200
        assert client.post("/api/teach/grab", json={"handle": [0.0, 0.0, 0.0]}).json()["held"]
        for k in range(1, 21):
            client.post("/api/teach/move", json={"handle": [0.001 * k, 0.0, 0.0]})
            time.sleep(0.05)  # the moves spread over the second the client listens
        count = listening.result()
    client.post("/api/teach/release")
    client.post("/api/teach/reset")
    assert count >= 10  # the scene's geometry, then pose updates
    assert studio.scene.frames > frames_before
    # once the arm is at rest again its frames are not pushed
    still = client.get("/api/diagnostics").json()["scene"]["still"]
    wait_for(
        lambda: client.get("/api/diagnostics").json()["scene"]["still"],
        lambda n: n > still + 30,
        timeout=20,
    )
    push = client.get("/api/diagnostics").json()["sim"]["scene_push_ms"]
    assert push["count"] > 0


def test_headless_run_and_its_record(inproc, trained):
    client, _ = inproc
    r = client.post(
        "/api/runs",
        json={
            "model_id": trained["model_id"],
            "realtime": False,
            "disturbance": {"kind": "shift", "shift_mm": 1.0},
        },
    )
    assert r.status_code == 202, r.text
    run = wait_run(client, r.json()["id"], timeout=60)
    assert run["status"] in ("succeeded", "failed", "stopped") and run["outcome"]
    assert run["params"]["disturbance"]["shift_mm"] == 1.0 and not run["params"]["realtime"]
    full = client.get(f"/api/runs/{run['id']}", params={"stride": 5}).json()
    assert {"t", "force", "position", "reference", "classification"} <= set(full["traces"])
    assert [e["kind"] for e in full["events"]][0] == "disturbance"
    assert any(x["id"] == run["id"] for x in client.get("/api/runs").json())


def test_a_run_takes_the_safety_stop_s_limits(inproc, trained):
    """A 1 mm vibration stops a run under a 0.5 mm amplitude limit (never by default); the
    stop names that limit, the run keeps the limits asked for, and a band outside 0-2 mm
    is refused with what is allowed."""
    client, _ = inproc
    vibration = {"kind": "vibration", "amplitude_mm": 1.0, "frequency_hz": 1.0}
    bad = client.post(
        "/api/runs",
        json={"model_id": trained["model_id"], "disturbance": vibration, "amplitude_band_mm": 3},
    )
    assert bad.status_code == 422 and "amplitude_band_mm" in bad.text, bad.text
    assert "less than or equal to 2" in bad.text, bad.text
    body = {
        "model_id": trained["model_id"],
        "realtime": False,
        "disturbance": vibration,
        "amplitude_limit_mm": 0.5,
        "amplitude_band_mm": 0.1,
    }
    r = client.post("/api/runs", json=body)
    assert r.status_code == 202, r.text
    run = wait_run(client, r.json()["id"], timeout=60)
    assert run["status"] == "stopped", run["outcome"]
    assert run["params"]["amplitude_limit_mm"] == 0.5 and run["params"]["amplitude_band_mm"] == 0.1
    events = client.get(f"/api/runs/{run['id']}", params={"traces": "false"}).json()["events"]
    stop = next(e for e in events if e["kind"] == "stop")
    assert "above the limit 0.5 mm" in str(stop), stop


def test_vibration_experiment_in_the_background(inproc, trained):
    client, _ = inproc
    r = client.post(
        "/api/experiments/vibration",
        json={
            "model_id": trained["model_id"],
            "freqs_hz": [1.0],
            "amplitude_mm": 1.0,
            "trials": 1,
        },
    )
    assert r.status_code == 202, r.text
    exp_id = r.json()["id"]
    again = client.post("/api/experiments/vibration", json={"model_id": trained["model_id"]})
    assert again.status_code == 429 and again.json()["error"] == "busy"  # one at a time
    done = wait_for(
        lambda: client.get(f"/api/experiments/{exp_id}").json(),
        lambda e: not e["active"],
        timeout=120,
    )
    assert done["status"] == "succeeded", done["outcome"]
    rows = done["outcome"]["rows"]
    assert [(row["freq_hz"], row["controller"]) for row in rows] == [
        (1.0, "admittance"),
        (1.0, "impedance"),
    ]
    full = client.get(f"/api/experiments/{exp_id}", params={"traces": "true", "stride": 50})
    assert "f1_admittance.force" in full.json()["traces"]


@pytest.fixture
def fresh_app(tmp_path):
    from app.server import create_app
    from app.settings import Settings

    app = create_app(Settings(data_dir=tmp_path / "fresh", port=0, viser_port=0, sample=True))
    with make_client(app) as client:
        yield client


def test_first_start_adds_a_sample_session_a_newcomer_can_use(fresh_app):
    client = fresh_app
    t0 = time.monotonic()
    health = client.get("/api/health").json()
    assert time.monotonic() - t0 < 1.0  # answers at once, synthesis in the background
    assert health["sample"]["status"] in ("pending", "running", "done")
    done = wait_for(
        lambda: client.get("/api/health").json()["sample"],
        lambda s: s["status"] in ("done", "failed"),
        timeout=120,
        period=0.5,
    )
    assert done == {"status": "done", "progress": 1.0, "demos": 6, "error": None}
    demos = client.get("/api/demos", params={"session": "sample"}).json()
    assert len(demos) == 6 and all(d["complete"] for d in demos)
    assert [d["seed"] for d in demos] == list(range(6))
    r = client.post(
        "/api/models", json={"demo_ids": [d["id"] for d in demos]}, params={"wait": "true"}
    )
    assert r.status_code == 201, r.text
    run = client.post("/api/runs", json={"model_id": r.json()["id"], "realtime": False}).json()
    assert wait_run(client, run["id"], timeout=60)["status"] == "succeeded"
    synth_jobs = [j for j in client.get("/api/jobs").json() if j["kind"] == "synth"]
    assert synth_jobs and synth_jobs[0]["ref"]["sample"] is True
    wait_job(client, synth_jobs[0]["id"])
