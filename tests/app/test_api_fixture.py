"""The jack's pose over REST: read, move, refuse, and carried by what is recorded."""

from __future__ import annotations

import pytest

from tests.app.conftest import wait_samples


@pytest.fixture
def home(inproc):
    client, _ = inproc
    yield client
    assert client.put("/api/fixture", json={}).status_code == 200  # back to the default


def test_move_the_jack_and_read_it_back(home):
    r = home.put("/api/fixture", json={"x_mm": 20, "y_mm": -10, "yaw_deg": 15})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["x_mm"] == pytest.approx(20) and out["yaw_deg"] == pytest.approx(15)
    assert not out["default"]
    assert out["axis"] == pytest.approx([-0.258819, 0.965926, 0.0], abs=1e-6)
    assert home.get("/api/fixture").json()["mouth"] == pytest.approx(out["mouth"])
    state = home.get("/api/state").json()
    assert state["fixture_pose"] == pytest.approx({"x_mm": 20, "y_mm": -10, "yaw_deg": 15})


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ({"x_mm": 61}, "x_mm: must be within -60 to 60 mm"),
        ({"y_mm": -75}, "y_mm: must be within -60 to 60 mm"),
        ({"yaw_deg": 31}, "yaw_deg: must be within -30 to 30 deg"),
        ({"yaw": 10}, "yaw"),
    ],
)
def test_a_pose_out_of_range_is_422_naming_the_range(home, body, words):
    r = home.put("/api/fixture", json=body)
    assert r.status_code == 422 and words in r.json()["detail"], r.text
    assert home.get("/api/fixture").json()["default"]


def test_moving_the_jack_while_recording_is_409_and_the_demo_keeps_its_pose(home):
    assert home.put("/api/fixture", json={"x_mm": -15, "yaw_deg": -10}).status_code == 200
    assert home.post("/api/recordings/start", json={}).status_code == 201
    wait_samples(home)
    r = home.put("/api/fixture", json={"x_mm": 0})
    assert r.status_code == 409 and "being recorded" in r.json()["detail"]
    demo = home.post("/api/recordings/stop").json()
    meta = home.get(f"/api/demos/{demo['id']}/data").json()["metadata"]
    assert meta["fixture_pose"]["x"] == pytest.approx(-0.015)
    assert meta["fixture_pose"]["yaw"] == pytest.approx(-0.174533, abs=1e-6)
    assert len(meta["start_position"]) == 3
    assert home.delete(f"/api/demos/{demo['id']}").status_code == 204
