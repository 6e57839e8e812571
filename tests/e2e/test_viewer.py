"""The viser view in Chromium: the cell renders, the gizmo teaches, the panel learns, one
browser drives while the others watch.

Each test opens the viser page of the session's ``studio`` (``--lite``) with a
real mouse. The gizmo is found on screen from the known starting camera
(:func:`app.viewer.scene.camera_pose`): the TCP is projected into the viewport and
the red (x) and blue (z) arrows are located by colour next to their
projections (the panel's *Jack close-up* camera, the view the gizmo is large in, is
pressed first). Results are read back through ``GET /api/state`` and through
the panel's own text (readout, drag line, scene line), i.e. what a person sees.
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from app.viewer.camera import CAMERA_FOV_DEG, camera_pose
from app.viewer.gizmo import GIZMO_SCALE
from tests.e2e.conftest import Studio, drawn, shot
from tests.support import wait_for

W, H = 1400, 900
_READOUT = r"^F \(.*\) N · \|F\|"
_DELTA = re.compile(r"handle Δ \(([^)]*)\) mm → target Δ \(([^)]*)\) mm · scale ([\d.]+)")
_LOOK = re.compile(r"looking at \(([^)]*)\) mm")


# -- helpers ------------------------------------------------------------------------------


class Camera:
    """The viewer's starting pinhole camera (OpenCV axes: x right, y down, z forward)."""

    def __init__(self, mouth: np.ndarray) -> None:
        look_at, self.pos = camera_pose(mouth)
        f = look_at - self.pos
        self.f = f / np.linalg.norm(f)
        r = np.cross(self.f, [0.0, 0.0, 1.0])
        self.r = r / np.linalg.norm(r)
        self.d = np.cross(self.f, self.r)
        self.px = (H / 2) / np.tan(np.deg2rad(CAMERA_FOV_DEG) / 2)

    def project(self, p: np.ndarray) -> np.ndarray:
        """Pixel (u, v) of the base-frame point ``p`` [m]."""
        c = np.asarray(p, float) - self.pos
        z = c @ self.f
        return np.array([W / 2 + self.px * (c @ self.r) / z, H / 2 + self.px * (c @ self.d) / z])


def _state(studio: Studio) -> dict[str, Any]:
    return studio.http.get("/api/state").json()


def _open(new_page: Any, studio: Studio) -> Any:
    """A fresh browser on the viser page with its panel built."""
    page = new_page(W, H)
    page.goto(studio.viser_url)
    page.get_by_role("button", name="Take control").wait_for()
    page.get_by_text("Scene: force arrow").wait_for()
    drawn(page)  # the first frames of software WebGL
    return page


def _camera(page: Any, label: str, name: str, expect: np.ndarray) -> None:
    """Press the camera button ``label`` and wait until the browser reports looking at
    ``expect`` (3,) [m] (within 1 mm)."""
    page.get_by_role("button", name=label, exact=True).click()

    def there() -> bool:
        m = _LOOK.search(_wait_text(page, rf"camera: {name} · looking at"))
        seen = np.array(m.group(1).split(","), float) * 1e-3 if m else np.full(3, np.inf)
        return bool(np.abs(seen - expect).max() < 1e-3)

    wait_for(there, timeout=30, period=0.3, what=f"the camera to reach the {name} preset")
    page.mouse.move(30, 880)  # off the scene
    drawn(page)


def _pixels(page: Any, artifacts: Path, name: str) -> np.ndarray:
    path = shot(page, artifacts, name)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _near(mask: np.ndarray, uv: np.ndarray, radius: int = 14) -> tuple[int, int]:
    """The pixel of ``mask`` closest to ``uv`` within ``radius``."""
    ys, xs = np.nonzero(mask)
    d = np.hypot(xs - uv[0], ys - uv[1])
    assert d.size and d.min() <= radius, f"no gizmo pixel within {radius} px of {uv.round()}"
    i = int(np.argmin(d))
    return int(xs[i]), int(ys[i])


def _has_near(mask: np.ndarray, uv: np.ndarray, radius: int) -> bool:
    ys, xs = np.nonzero(mask)
    return bool(xs.size) and float(np.hypot(xs - uv[0], ys - uv[1]).min()) <= radius


def _red(a: np.ndarray) -> np.ndarray:
    return (a[..., 0] > 200) & (a[..., 1] < 90) & (a[..., 2] > 50) & (a[..., 2] < 150)


def _blue(a: np.ndarray) -> np.ndarray:
    return (a[..., 0] < 90) & (a[..., 1] > 90) & (a[..., 1] < 170) & (a[..., 2] > 200)


def _drag(
    page: Any,
    start: tuple[int, int],
    delta: np.ndarray,
    *,
    notice: str | None = None,
    held: Any = None,
) -> None:
    """Press at ``start``, move by ``delta`` px in 12 steps, release. With ``notice``: a
    notification matching it must show while the button is held (software WebGL makes
    each step slow, so a short-lived notice may be gone by the end); ``held()`` runs
    just before the release."""
    # the pauses pace the drag as a hand's (software WebGL: a frame per step at most)
    page.mouse.move(*start)
    time.sleep(0.3)
    page.mouse.down()
    if notice is not None:
        _wait_text(page, notice, timeout=20)
    time.sleep(0.3)
    page.mouse.move(start[0] + float(delta[0]), start[1] + float(delta[1]), steps=12)
    time.sleep(0.3)
    if held is not None:
        held()
    page.mouse.up()
    page.mouse.move(40, 700)  # off the gizmo (no hover colour in the next shot)


def _text(page: Any, prefix: str) -> str:
    return page.get_by_text(prefix).first.inner_text()


def _wait_text(page: Any, pattern: str, timeout: float = 60.0) -> str:
    """The first text on the page that matches ``pattern``, read in the same poll that
    finds it (a wait, then a second lookup, races a panel that redraws in between)."""
    found = re.compile(pattern)
    texts = page.get_by_text(found)
    matching = wait_for(
        lambda: [text for text in texts.all_inner_texts() if found.search(text)],
        timeout=timeout,
        period=0.1,
        what=f"a text matching {pattern!r} on the page",
    )
    return matching[0]


def _settled_text(page: Any, pattern: str, hold: float = 1.0, timeout: float = 30.0) -> str:
    """The text matching ``pattern`` once it has stayed the same for ``hold`` s (the
    panel's line follows the updates the browser sends, the last one a frame or two
    after the mouse is released)."""
    text = _wait_text(page, pattern)
    since = time.monotonic()

    def unchanged_for() -> float:
        nonlocal text, since
        now = _wait_text(page, pattern)
        if now != text:
            text, since = now, time.monotonic()
        return time.monotonic() - since

    wait_for(
        unchanged_for,
        lambda held: held >= hold,
        timeout=timeout,
        period=0.2,
        what=f"{pattern!r} to stay the same for {hold} s",
    )
    return text


def _vec(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split(",")]) * 1e-3


def _settled(studio: Studio) -> dict[str, Any]:
    """The state once the arm has stopped moving (|v| < 1 mm/s)."""
    return studio.wait(
        lambda: _state(studio),
        lambda s: bool(np.linalg.norm(s["tcp_velocity"][:3]) < 1e-3),
        timeout=20,
    )


# -- tests ----------------------------------------------------------------------------------


def test_gizmo_drag_moves_target_by_scale_and_shows_force(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    page = _open(new_page, studio)
    _wait_text(page, r"Control: you")
    tcp = np.array(home["tcp_position"])
    _camera(page, "Jack close-up", "jack", camera_pose(tcp - np.array([0.0, 0.0, 0.06]))[0])
    a = _pixels(page, artifacts, "teach-0-home")
    centre = a[H // 4 : 3 * H // 4, W // 4 : W // 2]
    assert centre.std() > 10.0, "the 3-D view's centre is uniform: the cell did not render"

    assert studio.http.put("/api/teach/scale", json={"scale": 2.0}).status_code == 200
    slider = page.get_by_role("slider").first  # the panel follows the REST change
    studio.wait(lambda: slider.get_attribute("aria-valuenow"), lambda v: v == "2")

    tcp = np.array(home["tcp_position"])
    cam = Camera(tcp - np.array([0.0, 0.0, 0.06]))  # the jack's mouth is 60 mm below home
    origin = cam.project(tcp)
    # Along the x arrow: 60 % of its length from the centre, 30 px further along it.
    on_x = cam.project(tcp + [0.6 * GIZMO_SCALE, 0.0, 0.0])
    axis_px = (on_x - origin) / (0.6 * GIZMO_SCALE)  # pixels per metre of x
    start = _near(_red(a), on_x)
    drag_px = 30.0 * axis_px / np.linalg.norm(axis_px)
    _drag(page, start, drag_px)

    _wait_text(page, r"drag: handle Δ .* moves")
    studio.wait(lambda: _state(studio), lambda s: not s["held"], timeout=20)
    line = _settled_text(page, r"drag: handle Δ .* moves")  # the drag's last update
    m = _DELTA.search(line)
    assert m, line
    handle, target, scale = _vec(m.group(1)), _vec(m.group(2)), float(m.group(3))
    assert scale == 2.0
    moved = np.array(_state(studio)["target"]) - np.array(home["target"])
    np.testing.assert_allclose(moved, 2.0 * handle, atol=2e-4)  # target = scale x drag
    np.testing.assert_allclose(target, moved, atol=2e-4)
    expected = 30.0 / np.linalg.norm(axis_px)  # the drag in metres along x
    assert abs(handle[0] - expected) < 0.35 * expected, (handle, expected)
    assert np.abs(handle[1:]).max() < 1e-4

    # Then straight down with the z arrow: the plug lands beside the jack's opening and
    # is blocked, the spring stretches and the force grows past the limit.
    after = _settled(studio)
    b = _pixels(page, artifacts, "teach-1-moved")
    tcp = np.array(after["tcp_position"])
    on_z = cam.project(tcp + [0.0, 0.0, 0.6 * GIZMO_SCALE])
    readout0 = _wait_text(page, _READOUT)
    _drag(page, _near(_blue(b), on_z), np.array([0.0, 200.0]))
    _wait_text(page, r"Force above the limit", timeout=30)
    studio.wait(lambda: _state(studio), lambda s: s["force_magnitude"] > 15.0, timeout=20)
    scene = _wait_text(page, r"Scene: force arrow: [\d.]+ N limit", timeout=30)
    assert "limit" in scene
    _wait_text(page, r"plot: \d+ samples · peak \|F\| (1[5-9]|[2-9]\d)\.\d N", timeout=30)
    readout = _wait_text(page, _READOUT)
    assert readout != readout0 and "LIMIT" in readout, readout
    shot(page, artifacts, "teach-2-blocked")

    page.get_by_role("button", name="Reset cell").click()
    studio.wait(lambda: _state(studio), lambda s: s["force_magnitude"] < 1.0, timeout=30)


def test_second_browser_watches_and_cannot_move_the_robot(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    first = _open(new_page, studio)
    holder = re.search(r"viewer #(\d+)", _wait_text(first, r"Control: you \(viewer #\d+\)"))
    assert holder
    second = _open(new_page, studio)
    tcp = np.array(home["tcp_position"])
    _camera(second, "Jack close-up", "jack", camera_pose(tcp - np.array([0.0, 0.0, 0.06]))[0])
    label = _wait_text(second, rf"Control: viewer #{holder.group(1)} · you .* watch")
    assert "watch" in label
    assert second.get_by_role("button", name="Take control").is_disabled()
    assert second.get_by_role("button", name="Learn").is_disabled()
    assert second.get_by_role("button", name="Record").is_disabled()

    tcp = np.array(home["tcp_position"])
    cam = Camera(tcp - np.array([0.0, 0.0, 0.06]))
    on_x = cam.project(tcp + [0.6 * GIZMO_SCALE, 0.0, 0.0])
    a = _pixels(second, artifacts, "control-second-0")
    before = _state(studio)["target"]
    start = _near(_red(a), on_x)
    moved: list[np.ndarray] = []
    _drag(
        second,
        start,
        (on_x - cam.project(tcp)) * 0.8,
        notice=r"Watching",
        held=lambda: moved.append(_pixels(second, artifacts, "control-second-1-dragging")),
    )
    time.sleep(1.0)  # time passes on purpose: the watcher's drag must move nothing in it
    np.testing.assert_allclose(_state(studio)["target"], before, atol=1e-6)
    assert not _state(studio)["held"]
    # The watcher's own gizmo did move under the mouse (nobody else's)...
    with pytest.raises(AssertionError):
        _near(_red(moved[0]), on_x, radius=6)
    # ... and snaps back to the TCP once released.
    studio.wait(
        lambda: _red(_pixels(second, artifacts, "control-second-2-released")),
        lambda mask: _has_near(mask, on_x, 6),
        timeout=20,
        period=0.5,
    )
    shot(first, artifacts, "control-first-holder")


def test_learn_in_the_panel_draws_the_tube(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    page = _open(new_page, studio)
    _wait_text(page, r"Control: you")
    page.get_by_role("button", name="Show demonstrations").click()
    _wait_text(page, r"demos: \d+ lines", timeout=30)

    page.get_by_role("button", name="Learn").click()
    scene = _wait_text(page, r"tube: \d+ ellipsoids", timeout=120)
    tube = int(re.search(r"tube: (\d+) ellipsoids", scene).group(1))  # type: ignore[union-attr]
    assert 20 <= tube <= 300
    _wait_text(page, r"Model \d+ learned", timeout=30)
    _wait_text(page, r"model \d+ ready", timeout=30)
    assert re.search(r"expected_force: \d+ arrows", _text(page, "Scene:"))
    shot(page, artifacts, "learn-1-tube")

    page.get_by_role("button", name="Force field").click()
    verdict = _wait_text(page, r"force field of model \d+: (safe|unsafe)", timeout=60)
    assert "safe" in verdict
    _wait_text(page, r"field: 81 arrows", timeout=30)
    shot(page, artifacts, "learn-2-field")
    # Execute under a small vibration: the live state (S, H, class, Rc), then the outcome.
    _select(page, "Disturbance", "vibration")
    amplitude = page.get_by_label("Vibration [mm]")
    amplitude.fill("0.5")
    amplitude.press("Tab")
    page.get_by_role("button", name="Execute").click()
    live = _wait_text(page, r"execution run \d+: follow", timeout=30)
    assert re.search(r"S \(x y z\) .* · H .* · class .* · Rc", live), live
    outcome = _wait_text(page, r"execution run \d+ (succeeded|failed|stopped)", timeout=90)
    run_id = int(re.search(r"run (\d+)", outcome).group(1))  # type: ignore[union-attr]
    run = studio.http.get(f"/api/runs/{run_id}", params={"traces": False}).json()
    assert run["params"]["disturbance"]["kind"] == "vibration"
    assert run["params"]["disturbance"]["amplitude_mm"] == 0.5
    shot(page, artifacts, "learn-3-executed")


def _select(page: Any, label: str, option: str) -> None:
    """Pick ``option`` in the panel's dropdown labelled ``label``."""
    page.get_by_label(label).click()
    page.get_by_role("option", name=option, exact=True).click()


# -- the overlay geometry (no browser) --------------------------------------------------------


def test_tube_ellipsoids_reproduce_their_covariances() -> None:
    from app.viewer.overlay_geometry import ellipsoid_poses

    rng = np.random.default_rng(7)
    a = rng.normal(size=(64, 3, 3)) * 1e-3
    cov = a @ np.swapaxes(a, 1, 2)
    cov[:4] = np.diag([1e-6, 4e-6, 9e-6])  # axis-aligned: eigenvectors are permutations
    wxyz, scales = ellipsoid_poses(cov, sigmas=1.0, min_radius=0.0)
    w, x, y, z = wxyz.T
    rot = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    rebuilt = rot @ (scales[:, :, None] ** 2 * np.swapaxes(rot, 1, 2))
    np.testing.assert_allclose(rebuilt, cov, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(wxyz, axis=1), 1.0)


def test_batched_primitives_stay_few_and_well_formed() -> None:
    from app.viewer.overlay_geometry import arrow_points, decimate, polyline_segments, unit_sphere

    verts, faces = unit_sphere()
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)  # outward
    idx = decimate(10_701, 150)
    assert idx[0] == 0 and idx[-1] == 10_700 and len(idx) <= 150 and np.all(np.diff(idx) > 0)
    paths = [np.cumsum(np.ones((n, 3)), axis=0) for n in (5, 1000)]
    points, colors = polyline_segments(paths, at_most=200)
    assert points.shape == (4 + 199, 2, 3) and colors.shape == points.shape
    assert np.all(colors[:4] == colors[0, 0]) and np.any(colors[4] != colors[0, 0])
    arrows = arrow_points(
        np.zeros((2, 3)), np.array([[0, 0, 100.0], [0, 0, 0.0]]), m_per_unit=0.004, max_length=0.08
    )
    np.testing.assert_allclose(arrows[:, 1], [[0, 0, 0.08], [0, 0, 0]])
