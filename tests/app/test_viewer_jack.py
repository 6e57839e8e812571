"""The jack's pose in the 3-D view, without a browser: the planar gizmo's release becomes a
clamped pose for the fixture service (refused without control or while recording), the
camera presets frame the live mouth, and the panel's model line says where a model was
taught and whether the live pose lies inside that range."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from app.errors import Conflict
from app.viewer import text as gui_text
from app.viewer.camera import preset
from app.viewer.control import ControlLock
from app.viewer.display import Display
from app.viewer.fixture_gizmo import FixtureGizmos, gizmo_pose, live_pose, pose_from_gizmo
from app.viewer.overlays import Overlays
from app.viewer.preview import ReferencePreview, plug_mesh
from tests.app.conftest import wait_samples

DEFAULT_MOUTH = np.array([0.5, 0.0, 0.1])


def test_a_released_gizmo_gives_back_the_pose_it_was_put_at() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        x, y = rng.uniform(-0.06, 0.06, 2)
        yaw = rng.uniform(-math.radians(30), math.radians(30))
        position, wxyz = gizmo_pose(DEFAULT_MOUTH + [x, y, 0.0], yaw)
        got = pose_from_gizmo(position + [0.0, 0.0, 0.02], wxyz, DEFAULT_MOUTH)  # z ignored
        assert got["x_mm"] == pytest.approx(x * 1e3, abs=0.01)
        assert got["y_mm"] == pytest.approx(y * 1e3, abs=0.01)
        assert got["yaw_deg"] == pytest.approx(math.degrees(yaw), abs=0.01)


def test_a_gizmo_released_out_of_range_is_clamped_to_the_range() -> None:
    position, wxyz = gizmo_pose(DEFAULT_MOUTH + [0.09, -0.2, 0.0], math.radians(-75.0))
    assert pose_from_gizmo(position, wxyz, DEFAULT_MOUTH) == {
        "x_mm": 60.0,
        "y_mm": -60.0,
        "yaw_deg": -30.0,
    }


@pytest.fixture
def jack(inproc: tuple[Any, Any]) -> Iterator[tuple[Any, Any, FixtureGizmos, list[tuple]]]:
    """(client, studio, gizmos with viewer 1 holding control, notices); the jack goes back
    to its default pose afterwards."""
    client, st = inproc
    control = ControlLock()
    control.take(1)
    notices: list[tuple] = []
    gizmos = FixtureGizmos(st, control, lambda *a: notices.append(a))
    yield client, st, gizmos, notices
    gizmos.stop()
    client.post("/api/recordings/stop")
    assert client.put("/api/fixture", json={}).status_code == 200


def test_the_holders_release_moves_the_live_jack(jack) -> None:
    client, st, gizmos, _ = jack
    mouth0 = np.array(client.get("/api/fixture").json()["mouth"])
    position, wxyz = gizmo_pose(mouth0 + [0.02, -0.015, 0.0], math.radians(10.0))
    gizmos.move(1, position, wxyz)
    fx = client.get("/api/fixture").json()
    assert (fx["x_mm"], fx["y_mm"], fx["yaw_deg"]) == pytest.approx((20.0, -15.0, 10.0))
    np.testing.assert_allclose(fx["mouth"], mouth0 + [0.02, -0.015, 0.0], atol=1e-9)
    mouth, yaw, default = live_pose(st)
    np.testing.assert_allclose(default, mouth0, atol=1e-12)
    assert yaw == pytest.approx(math.radians(10.0))
    # far beyond the range: the jack goes to its edge, it is not refused
    position, wxyz = gizmo_pose(mouth0 + [0.2, 0.0, 0.0], 0.0)
    gizmos.move(1, position, wxyz)
    assert client.get("/api/fixture").json()["x_mm"] == pytest.approx(60.0)
    assert gizmos.moves == 2


def test_a_release_without_control_or_while_recording_is_refused(jack) -> None:
    client, _, gizmos, notices = jack
    before = client.get("/api/fixture").json()
    mouth0 = np.array(before["mouth"]) - [before["x_mm"] / 1e3, before["y_mm"] / 1e3, 0.0]
    position, wxyz = gizmo_pose(mouth0 + [0.01, 0.0, 0.0], 0.0)
    with pytest.raises(Conflict, match="has control"):
        gizmos.move(2, position, wxyz)
    r = client.post("/api/recordings/start", json={"session": "sample"})
    assert r.status_code in (200, 201), r.text
    with pytest.raises(Conflict, match="recording"):
        gizmos.move(1, position, wxyz)
    # the release path (the worker) shows the service's refusal to that browser
    gizmos._release(1, _Pending(), position, wxyz)
    assert notices and notices[-1][1] == "Jack not moved" and "recording" in notices[-1][2]
    assert "recording" in gizmos.last_error[1]
    assert client.get("/api/fixture").json()["x_mm"] == before["x_mm"]
    wait_samples(client)  # a demonstration needs 2 samples (10 ms apart)
    stopped = client.post("/api/recordings/stop")
    assert stopped.status_code == 200, stopped.text
    client.delete(f"/api/demos/{stopped.json()['id']}")
    line = gui_text.jack_panel_line({"x_mm": 0.0, "y_mm": 0.0, "yaw_deg": 0.0}, False, "no")
    assert line.startswith("jack: default pose") and "**refused**: no" in line


class _Pending:
    pending = True
    shown = None


def test_the_camera_presets_frame_the_live_mouth(jack) -> None:
    client, st, _, _ = jack
    server = st.viser_server
    cell = st.sim.cell
    display = Display(
        None,
        Overlays(server),
        ReferencePreview(server, plug_mesh(cell.model, cell.tcp_site)),
        lambda: cell.jack_frame().origin,
    )
    assert client.put("/api/fixture", json={"x_mm": -30, "y_mm": 25, "yaw_deg": -12}).is_success
    mouth = np.array(client.get("/api/fixture").json()["mouth"])
    np.testing.assert_allclose(display.mouth, mouth)
    for name in ("overview", "jack"):
        moved = preset(name, display.mouth)
        home = preset(name, mouth - [-0.03, 0.025, 0.0])
        np.testing.assert_allclose(moved.look_at - home.look_at, [-0.03, 0.025, 0.0], atol=1e-12)


def test_the_model_line_says_the_taught_range_and_inside_or_outside() -> None:
    meta = {
        "taught_poses": [
            {"x_mm": 0.0, "y_mm": 0.0, "yaw_deg": 0.0},
            {"x_mm": 40.0, "y_mm": -30.0, "yaw_deg": 20.0},
        ],
        "task_frames": True,
    }
    inside = gui_text.poses_line(meta, {"x_mm": 20.0, "y_mm": -15.0, "yaw_deg": 10.0})
    assert inside == (
        "jack: taught at 2 poses: x +0.0…+40.0 mm, y −30.0…+0.0 mm, yaw +0.0…+20.0° · "
        "task-parameterised · live pose inside the taught range"
    )
    outside = gui_text.poses_line(meta, {"x_mm": 20.0, "y_mm": 15.0, "yaw_deg": 10.0})
    assert outside.endswith("**live pose outside the taught range**")
    plain = gui_text.poses_line({}, {"x_mm": 0.0, "y_mm": 0.0, "yaw_deg": 0.0})
    assert plain == (
        "jack: taught at x +0.0 mm, y +0.0 mm, yaw +0.0° · plain (base frame) · "
        "live pose inside the taught range"
    )
    info = {"id": 4, "demo_ids": [1, 2], "metadata": meta}
    assert gui_text.model_line(info, {"x_mm": 20.0, "y_mm": 15.0, "yaw_deg": 10.0}).endswith(
        outside
    )
