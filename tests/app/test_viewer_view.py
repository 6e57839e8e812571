"""The view's parts on a real viser server (no browser): the preview plug follows the time
slider's t, the ghost arm hides mjviser's meshes and moves translucent copies, "auto"
ghosts the arm while something is drawn along the path, and the camera presets frame
what they say."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from app.viewer.camera import CAMERA_FOV_DEG, follow_pose, preset
from app.viewer.display import Display
from app.viewer.ghost import GhostArm, arm_bodies
from app.viewer.overlay_geometry import FORCE_RAMP, force_colors
from app.viewer.overlays import Overlays
from app.viewer.preview import ReferencePreview, plug_mesh, reference_at
from app.viewer.scene import start_viser
from sim import Cell


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


@pytest.fixture
def server() -> Iterator[object]:
    s = start_viser("127.0.0.1", 0)
    yield s
    s.stop()


def _reference(n: int = 300) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 7.3, n)
    p = np.stack([0.5 + 0.002 * np.sin(t), 0.001 * t, 0.16 - 0.07 * t / t[-1]], axis=1)
    return t, p


def test_scrubbing_moves_the_preview_plug_to_the_reference_at_t(server, cell) -> None:
    mesh = plug_mesh(cell.model, cell.tcp_site)
    assert mesh[0].shape[0] > 8 and np.abs(mesh[0]).max() <= 0.031  # the plug, no adapter
    preview = ReferencePreview(server, mesh)
    assert preview.scrub(1.0) is None and not preview.shown
    t, p = _reference()
    preview.show(t + 2.0, p, cell.state().tcp_quat)  # any start time: shown from 0
    assert preview.duration == pytest.approx(7.3)
    for at in (0.0, 1.234, 5.5, 7.3):
        drawn = preview.scrub(at)
        assert drawn is not None and preview.position is not None
        np.testing.assert_allclose(preview.position, reference_at(t, p, at), atol=1e-9)
        k = int(np.searchsorted(t, at))
        assert np.linalg.norm(drawn - p[min(k, len(t) - 1)]) < 2e-4  # near the sample
    preview.scrub(99.0)  # clamped to the end
    assert preview.position is not None
    np.testing.assert_allclose(preview.position, p[-1])
    preview.scrub(2.0)
    preview.play(True)
    assert preview.advance(0.5) and preview.at == pytest.approx(2.5)
    preview.hide()
    assert not preview.shown and not preview.advance(0.1)


def test_ghost_arm_hides_the_meshes_and_moves_copies(server, cell) -> None:
    model = cell.model
    names = {model.body(b).name for b in arm_bodies(model)}
    assert {"plug", "panda0_link7", "panda0_link1"} <= names
    assert "fixture" not in names and "panda0_link0" not in names  # the jack stays
    ghost = GhostArm(server, model)
    data = mujoco.MjData(model)
    data.qpos[:7] = [0.1, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7]
    mujoco.mj_forward(model, data)
    ghost.set_mode("ghost", data)
    assert all(not f.visible for f in ghost._frames)  # mjviser's meshes hang below these
    for b, handle in ghost._copies:
        assert handle.visible
        np.testing.assert_allclose(handle.position, data.xpos[b], atol=1e-6)
    ghost.set_mode("hidden")
    assert not any(h.visible for _, h in ghost._copies) and not any(
        f.visible for f in ghost._frames
    )
    ghost.set_mode("solid")
    assert all(f.visible for f in ghost._frames)
    with pytest.raises(ValueError, match="allowed: solid, ghost, hidden"):
        ghost.set_mode("glass")


class _Scene:
    def __init__(self) -> None:
        self.arm = "solid"

    def set_arm(self, mode: str) -> None:
        self.arm = mode


def test_auto_ghosts_the_arm_while_the_path_has_overlays(server, cell) -> None:
    overlays = Overlays(server)
    preview = ReferencePreview(server, plug_mesh(cell.model, cell.tcp_site))
    scene = _Scene()
    display = Display(scene, overlays, preview, cell.mouth_home)
    assert display.sync() == "solid" and scene.arm == "solid"
    t, p = _reference()
    overlays.show_demos([p, p + 0.001], [7, 9])
    assert display.sync() == "ghost" and scene.arm == "ghost"
    assert "■ 7" in overlays.legend_html() and "■ 9" in overlays.legend_html()
    overlays.hide("demos")
    assert display.sync() == "solid"
    cov = np.tile(np.eye(3) * 1e-6, (len(t), 1, 1))
    force = np.zeros((len(t), 3))
    force[:, 2] = np.linspace(0.0, -6.0, len(t))
    overlays.show_reference(p, cov, force)
    assert display.sync() == "ghost" and overlays.force_top == 6.0
    assert "0 – 6 N" in overlays.legend_html()
    display.set_arm("hidden")
    assert scene.arm == "hidden"
    display.set_arm("solid")
    assert scene.arm == "solid"  # a forced look wins over auto
    with pytest.raises(ValueError, match="allowed: auto"):
        display.set_arm("x")


def test_force_ramp_runs_from_blue_to_red() -> None:
    c = force_colors(np.array([0.0, 3.0, 6.0, 60.0]), 6.0)
    np.testing.assert_array_equal(c[0], FORCE_RAMP[0])
    np.testing.assert_array_equal(c[2], FORCE_RAMP[-1])
    np.testing.assert_array_equal(c[3], FORCE_RAMP[-1])  # clamped
    assert c[1][1] > c[0][1]  # through cyan/yellow in between


def _in_view(p: np.ndarray, look_at: np.ndarray, position: np.ndarray, aspect: float) -> bool:
    f = (look_at - position) / np.linalg.norm(look_at - position)
    r = np.cross(f, [0, 0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    c = p - position
    z = c @ f
    half = np.tan(np.deg2rad(CAMERA_FOV_DEG) / 2)
    return bool(z > 0 and abs(c @ u) / z < half and abs(c @ r) / z < half * aspect)


def test_presets_frame_what_they_say(cell) -> None:
    mouth, home = cell.mouth_home, cell.home_position
    ov = preset("overview", mouth)
    jack = preset("jack", mouth)
    for point in (mouth, home, np.array([0.0, 0.0, 0.05]), np.array([0.3, 0.0, 0.65])):
        assert _in_view(point, ov.look_at, ov.position, 1.0), point  # arm base, top, jack
    assert np.linalg.norm(jack.position - jack.look_at) < 0.4  # 20 mm of jack > 4 degrees
    assert 0.02 / np.linalg.norm(mouth - jack.position) > np.deg2rad(4.0)
    assert 0.02 / np.linalg.norm(mouth - ov.position) < np.deg2rad(1.5)
    fol = preset("follow", mouth, home)
    np.testing.assert_allclose(fol.look_at, home)
    assert follow_pose(fol.look_at, fol.position, home + 1e-5) is None
    la, pos = follow_pose(fol.look_at, fol.position + [0, 0, 0.05], home + [0, 0.01, 0])  # type: ignore[misc]
    np.testing.assert_allclose(la, home + [0, 0.01, 0])
    np.testing.assert_allclose(pos - la, fol.position + [0, 0, 0.05] - fol.look_at)
    with pytest.raises(ValueError, match="allowed: overview, jack, follow"):
        preset("top", mouth)
