"""Assembly tasks over REST: the library, a task a user defines as JSON, sessions of a
task, and a square peg of our own going through teaching, learning and execution.

One in-process app of this module's own (real SQLite, real viser, real worker
processes): activating a session of another task rebuilds its live cell.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from sim import BUILTIN_TASKS
from tests.app.conftest import app_in_process, wait_job, wait_run

#: A task no other test names: a 9 mm square peg, 0.15 mm per side, a spring detent.
SQUARE_PEG: dict[str, Any] = {
    "name": "peg_square_9_test",
    "description": "a 9 mm square peg in a 9.3 mm square hole",
    "part": {
        "shape": "box",
        "width_mm": 9.0,
        "height_mm": 9.0,
        "length_mm": 25.0,
        "chamfer_mm": 0.5,
        "mass_g": 18.0,
    },
    "hole": {"clearance_mm": 0.15, "depth_mm": 14.0, "chamfer_mm": 1.0},
    "success": {"depth_tolerance_mm": 1.0, "lateral_tolerance_mm": 2.0},
}


@pytest.fixture(scope="module")
def app_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Any]]:
    """An app of its own: activating a session rebuilds its live cell."""
    with app_in_process(tmp_path_factory.mktemp("tasks")) as pair:
        yield pair


@pytest.fixture(scope="module")
def square(app_client: tuple[Any, Any]) -> dict[str, Any]:
    """The square peg defined, a session of it, two scripted demonstrations and a model."""
    client, _ = app_client
    r = client.post("/api/tasks", json=SQUARE_PEG)
    assert r.status_code == 201, r.text
    r = client.post("/api/sessions", json={"name": "square", "task": SQUARE_PEG["name"]})
    assert r.status_code == 201, r.text
    session = r.json()
    job = client.post(
        "/api/demos/synthesize", json={"session": "square", "count": 2, "seed": 3}
    ).json()
    demo_ids = wait_job(client, job["id"], timeout=300)["result"]["demo_ids"]
    learn = {"demo_ids": demo_ids, "clusters": 6, "components": 8}
    r = client.post("/api/models", json=learn, params={"wait": "true"})
    assert r.status_code == 201, r.text
    return {"session": session, "demo_ids": demo_ids, "model": r.json()}


def test_the_library_lists_every_built_in_task_with_its_dimensions(app_client):
    client, _ = app_client
    r = client.get("/api/tasks")
    assert r.status_code == 200
    listed = {t["name"]: t for t in r.json()}
    assert set(BUILTIN_TASKS) <= set(listed)
    for name, task in BUILTIN_TASKS.items():
        assert listed[name]["builtin"] is True
        assert listed[name]["summary"] == task.summary()
    one = client.get("/api/tasks/usb_a")
    assert one.status_code == 200 and one.json()["summary"]["hole_mm"] == [12.5, 5.12]
    missing = client.get("/api/tasks/no_such_task")
    assert missing.status_code == 404 and "rj45" in missing.json()["detail"]


def test_a_bad_specification_is_a_422_naming_the_field(app_client):
    client, _ = app_client
    bad = {**SQUARE_PEG, "name": "bad_peg", "hole": {"clearance_mm": -0.1, "depth_mm": 14.0}}
    r = client.post("/api/tasks", json=bad)
    assert r.status_code == 422, r.text
    assert r.json()["error"] == "invalid_parameter" and "clearance_mm" in r.json()["detail"]
    assert client.get("/api/tasks/bad_peg").status_code == 404


def test_a_taken_name_is_a_409(app_client, square):
    client, _ = app_client
    for name in ("rj45", SQUARE_PEG["name"]):
        r = client.post("/api/tasks", json={**SQUARE_PEG, "name": name})
        assert r.status_code == 409, r.text
        assert name in r.json()["detail"]


def test_a_session_has_a_task(app_client, square):
    client, _ = app_client
    assert square["session"]["task"] == SQUARE_PEG["name"]
    plain = client.post("/api/sessions", json={"name": "plain"}).json()
    assert plain["task"] == "rj45"
    r = client.post("/api/sessions", json={"name": "nowhere", "task": "dsub_9"})
    assert r.status_code == 422 and "usb_a" in r.json()["detail"]
    assert SQUARE_PEG["name"] in r.json()["detail"]
    listed = {s["name"]: s["task"] for s in client.get("/api/sessions").json()}
    assert listed["square"] == SQUARE_PEG["name"] and listed["plain"] == "rj45"


def test_the_square_peg_is_taught_learned_and_executed(app_client, square):
    client, _ = app_client
    for demo_id in square["demo_ids"]:
        assert client.get(f"/api/demos/{demo_id}").json()["task"] == SQUARE_PEG["name"]
    model = square["model"]
    assert model["task"] == SQUARE_PEG["name"] and model["dry_run"]["safe"], model
    r = client.post("/api/runs", json={"model_id": model["id"], "realtime": False})
    assert r.status_code == 202, r.text
    run = wait_run(client, r.json()["id"], timeout=300)
    assert run["params"]["task"] == SQUARE_PEG["name"]
    assert run["status"] == "succeeded", run["outcome"]


def test_a_model_of_another_task_is_refused_naming_both(app_client, square):
    client, _ = app_client
    body = {"model_id": square["model"]["id"], "session": "sample", "realtime": False}
    r = client.post("/api/runs", json=body)
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert SQUARE_PEG["name"] in detail and "'rj45'" in detail
    del body["realtime"]
    r = client.post("/api/sweeps", json={**body, "grid": {"seed": [0]}, "backend": "serial"})
    assert r.status_code == 422 and SQUARE_PEG["name"] in r.json()["detail"], r.text
    r = client.post("/api/experiments/vibration", json={**body, "freqs_hz": [1.0]})
    assert r.status_code == 422 and SQUARE_PEG["name"] in r.json()["detail"]


def test_activating_a_session_rebuilds_the_live_cell_for_its_task(app_client, square):
    client, st = app_client
    sid = square["session"]["id"]
    before = client.get("/api/state").json()
    r = client.post(f"/api/sessions/{sid}/activate")
    assert r.status_code == 200, r.text
    assert r.json() == {"session_id": sid, "task": SQUARE_PEG["name"], "rebuilt": True}
    state = client.get("/api/state").json()
    assert state["task"] == SQUARE_PEG["name"]
    assert state["scene_rebuilds"] == before["scene_rebuilds"] + 1
    assert st.sim.cell.task.name == SQUARE_PEG["name"]
    assert st.scene.model is st.sim.cell.model  # the view shows the new cell's parts
    again = client.post(f"/api/sessions/{sid}/activate").json()
    assert again["rebuilt"] is False
    sample = client.get("/api/sessions").json()[0]
    back = client.post(f"/api/sessions/{sample['id']}/activate").json()
    assert back == {"session_id": sample["id"], "task": "rj45", "rebuilt": True}
    assert client.get("/api/state").json()["task"] == "rj45"


def test_a_real_time_run_needs_its_task_in_the_live_cell(app_client, square):
    client, _ = app_client
    r = client.post("/api/runs", json={"model_id": square["model"]["id"]})
    assert r.status_code == 409 and "activate" in r.json()["detail"], r.text


def test_no_task_change_while_recording(app_client, square):
    client, _ = app_client
    assert client.post("/api/recordings/start", json={"session": "sample"}).status_code == 201
    try:
        r = client.post(f"/api/sessions/{square['session']['id']}/activate")
        assert r.status_code == 409, r.text
    finally:
        client.post("/api/recordings/stop")
