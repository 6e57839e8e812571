"""A skill that follows the jack, over REST: demonstrations at three jack poses learn a
task-parameterised model that executes at a new pose; the plain model from the same
demonstrations is refused there by the dry run."""

from __future__ import annotations

import pytest

from tests.app.conftest import wait_job, wait_run

TAUGHT = [
    {"x_mm": -25.0, "y_mm": 20.0, "yaw_deg": -12.0},
    {"x_mm": 25.0, "y_mm": -5.0, "yaw_deg": 3.0},
    {"x_mm": 5.0, "y_mm": -25.0, "yaw_deg": 14.0},
]


@pytest.fixture(scope="module")
def taught(inproc):
    client, _ = inproc
    job = client.post(
        "/api/demos/synthesize", json={"count": 6, "seed": 20, "fixture_poses": TAUGHT}
    ).json()
    ids = wait_job(client, job["id"], 300)["result"]["demo_ids"]
    tp = client.post("/api/models", json={"demo_ids": ids}, params={"wait": "true"})
    plain = client.post(
        "/api/models", json={"demo_ids": ids, "task_frames": "off"}, params={"wait": "true"}
    )
    assert tp.status_code == plain.status_code == 201, (tp.text, plain.text)
    yield {"ids": ids, "tp": tp.json(), "plain": plain.json()}
    assert client.put("/api/fixture", json={}).status_code == 200
    for i in ids:
        client.delete(f"/api/demos/{i}")


def test_demonstrations_carry_their_poses_and_the_model_is_task_parameterised(inproc, taught):
    client, _ = inproc
    poses = [
        client.get(f"/api/demos/{i}/data").json()["metadata"]["fixture_pose"] for i in taught["ids"]
    ]
    assert [round(p["x"] * 1e3, 6) for p in poses] == [-25.0, 25.0, 5.0] * 2
    info = taught["tp"]["poses"]
    assert info["task_parameterised"] and not taught["plain"]["poses"]["task_parameterised"]
    assert len(info["taught"]) == 6 and info["taught"][1]["yaw_deg"] == pytest.approx(3.0)


def test_the_tp_model_executes_at_a_new_pose_and_the_plain_one_is_refused(inproc, taught):
    client, _ = inproc
    assert client.put("/api/fixture", json={"x_mm": 15, "y_mm": -10, "yaw_deg": 8}).status_code
    model = client.get(f"/api/models/{taught['tp']['id']}", params={"reference": False}).json()
    assert model["poses"]["live_inside"] and model["poses"]["live"]["x_mm"] == pytest.approx(15)
    r = client.post("/api/runs", json={"model_id": taught["tp"]["id"], "realtime": False})
    assert r.status_code == 202, r.text
    run = wait_run(client, r.json()["id"])
    assert run["status"] == "succeeded" and run["outcome"]["success"], run["outcome"]
    assert run["params"]["fixture_pose"] == pytest.approx({"x_mm": 15, "y_mm": -10, "yaw_deg": 8})
    refused = client.post("/api/runs", json={"model_id": taught["plain"]["id"], "realtime": False})
    assert refused.status_code == 422 and refused.json()["error"] == "unsafe_reference"
    assert "penetrate" in refused.json()["detail"]


def test_outside_the_taught_range_is_said(inproc, taught):
    client, _ = inproc
    assert client.put("/api/fixture", json={"x_mm": 40, "yaw_deg": -20}).status_code == 200
    model = client.get(f"/api/models/{taught['tp']['id']}", params={"reference": False}).json()
    assert model["poses"]["live_inside"] is False
