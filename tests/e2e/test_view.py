"""What a teacher sees in the viser view (Chromium, ``serve --lite``): camera presets, the
tube along the taught path in its force colours (not hidden by the arm), and the preview
plug that a time slider moves along the reference.

Each preset is checked on screen: the browser reports its camera back to the server
and the panel prints where it looks (``camera: jack · looking at (...) mm``), which
must be the preset's point; then the cell's parts are found in the screenshot where a
pinhole camera at that pose projects them (the jack's black mouth, the arm's white
base). The tube is found by difference: the same view with the tube shown and hidden
(the arm translucent in both), around the projections of the API's reference samples,
each pixel that changed must have moved towards the colour the force ramp gives that
sample's expected |F|.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from app.viewer.camera import preset
from app.viewer.overlay_geometry import force_colors
from app.viewer.preview import reference_at
from tests.e2e.conftest import Studio, drawn
from tests.e2e.test_page import _ready_model
from tests.e2e.test_viewer import H, W, _camera, _open, _pixels, _select, _wait_text
from tests.support import wait_for


class Pinhole:
    """A pinhole camera at a preset's pose, the viewport W x H (viser's vertical FOV)."""

    def __init__(self, look_at: np.ndarray, position: np.ndarray, fov_deg: float) -> None:
        self.pos = np.asarray(position, float)
        f = np.asarray(look_at, float) - self.pos
        self.f = f / np.linalg.norm(f)
        r = np.cross(self.f, [0.0, 0.0, 1.0])
        self.r = r / np.linalg.norm(r)
        self.d = np.cross(self.f, self.r)
        self.px = (H / 2) / np.tan(np.deg2rad(fov_deg) / 2)

    def project(self, p: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) of base-frame points ``p`` (..., 3) [m]."""
        c = np.asarray(p, float) - self.pos
        z = c @ self.f
        u = W / 2 + self.px * (c @ self.r) / z
        return np.stack([u, H / 2 + self.px * (c @ self.d) / z], -1)


def _near(mask: np.ndarray, uv: np.ndarray, radius: float) -> int:
    ys, xs = np.nonzero(mask)
    return int((np.hypot(xs - uv[0], ys - uv[1]) <= radius).sum())


def _dark(a: np.ndarray) -> np.ndarray:
    return a.max(axis=-1) < 60


def _jack_in_view(
    page: Any, artifacts: Path, name: str, cam: Pinhole, top: np.ndarray
) -> np.ndarray:
    """A screenshot with the jack's black top around its projection: within 4 mm of the
    opening (at least 12 px), a tenth of the pixels dark (and at least 20). The disc
    scales with the view, so the jack gizmo's handles and the force field's arrows at
    the opening cannot cover it in a close view. Taken again for up to 15 s: the browser
    reports its camera before software WebGL has drawn the frame, and on a loaded
    machine that frame can take seconds."""
    uv = cam.project(top)
    radius = max(12.0, float(np.linalg.norm(cam.project(top + 0.004 * cam.r) - uv)))
    need = max(20, int(0.1 * np.pi * radius**2))
    shots: list[np.ndarray] = []

    def dark_pixels() -> int:
        shots.append(_pixels(page, artifacts, f"camera-{name}"))
        return _near(_dark(shots[-1]), uv, radius)

    wait_for(
        dark_pixels,
        lambda n: n >= need,
        timeout=15.0,
        period=1.0,
        what=f"{name}: a black jack at {uv.round()} ({need} dark pixels within {radius:.0f} px)",
    )
    return shots[-1]


def test_each_camera_preset_frames_its_part_of_the_cell(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    page = _open(new_page, studio)
    _wait_text(page, r"Control: you")
    # the view is shared: a tube or demonstrations an earlier test left drawn hide the jack
    page.get_by_role("button", name="Hide tube").click()
    page.get_by_role("button", name="Hide demonstrations").click()
    studio.wait(
        lambda: _wait_text(page, r"^Scene:"),
        lambda v: "tube:" not in v and "demos:" not in v,
        timeout=30,
    )
    tcp = np.array(home["tcp_position"])
    mouth = tcp - [0.0, 0.0, 0.06]
    top = mouth + [0.0, 0.0, 0.002]  # the jack's black top face around the opening
    for label, name in (("Overview", "overview"), ("Jack close-up", "jack")):
        p = preset(name, mouth, tcp)
        _camera(page, label, name, p.look_at)
        cam = Pinhole(p.look_at, p.position, p.fov_deg)
        uv = cam.project(top)
        assert 0 < uv[0] < W and 0 < uv[1] < H
        a = _jack_in_view(page, artifacts, name, cam, top)
        across = 0.01 * cam.r  # 20 mm across the view at the jack
        wide = np.linalg.norm(cam.project(mouth + across) - cam.project(mouth - across))
        if name == "overview":  # the whole cell: the arm's base and the jack at once
            base = cam.project(np.array([0.0, 0.0, 0.08]))
            assert 0 < base[0] < W and 0 < base[1] < H, base
            assert _near(a.min(axis=-1) > 150, base, 25) > 50, "no white arm base"
            assert wide < 30, wide
        else:  # close up: 20 mm of the jack spans many pixels
            assert wide > 60, wide

    # Follow: the camera goes with the plug when it moves.
    p = preset("follow", mouth, tcp)
    _camera(page, "Follow plug", "follow", p.look_at)
    _jack_in_view(page, artifacts, "follow", Pinhole(p.look_at, p.position, p.fov_deg), top)
    studio.http.post("/api/teach/grab")
    studio.http.post("/api/teach/move", json={"handle": (tcp + [0.0, 0.02, 0.02]).tolist()})
    studio.http.post("/api/teach/release")
    moved = studio.wait(
        lambda: studio.http.get("/api/state").json(),
        lambda s: bool(
            np.linalg.norm(np.array(s["tcp_velocity"][:3])) < 1e-3
            and np.linalg.norm(np.array(s["tcp_position"]) - tcp) > 0.015
        ),
        timeout=20,
    )
    _camera(page, "Follow plug", "follow", np.array(moved["tcp_position"]))
    page.get_by_role("button", name="Overview", exact=True).click()


def test_the_tube_shows_its_force_colours_around_the_taught_path(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    model_id = _ready_model(studio)
    ref = studio.http.get(f"/api/models/{model_id}", params={"rate_hz": 20}).json()["reference"]
    position, force = np.array(ref["position"]), np.array(ref["force"])
    page = _open(new_page, studio)
    _wait_text(page, r"Control: you")
    _select(page, "Model", f"model {model_id}")
    _select(page, "Arm", "ghost")
    tcp = np.array(home["tcp_position"])
    mouth = tcp - [0.0, 0.0, 0.06]
    p = preset("jack", mouth, tcp)
    _camera(page, "Jack close-up", "jack", p.look_at)
    page.get_by_role("button", name="Show tube").click()
    _wait_text(page, r"Scene: .*tube: \d+ ellipsoids", timeout=30)
    _wait_text(page, r"tube: expected \|F\|", timeout=30)  # the legend
    page.get_by_role("button", name="Hide tube").click()
    studio.wait(lambda: "tube:" in _wait_text(page, r"^Scene:"), lambda v: not v, timeout=30)
    drawn(page)
    hidden = _pixels(page, artifacts, "tube-hidden")
    page.get_by_role("button", name="Show tube").click()  # and leave it drawn for the next test
    _wait_text(page, r"Scene: .*tube: \d+ ellipsoids", timeout=30)

    magnitude = np.linalg.norm(force, axis=1)
    colors = force_colors(magnitude, max(1.0, float(np.ceil(magnitude.max())))).astype(float)
    cam = Pinhole(p.look_at, p.position, p.fov_deg)
    above = position[:, 2] > mouth[2] + 0.003  # inside the jack the jack hides it
    n = int(above.sum())
    assert n >= 10, n
    uvs = cam.project(position[above])

    def coloured() -> int:
        """Reference samples whose window turned towards their force colour."""
        drawn(page)
        shown = _pixels(page, artifacts, "tube-shown")
        found = 0
        for uv, c in zip(uvs, colors[above], strict=True):
            u, v = int(round(uv[0])), int(round(uv[1]))
            win = np.s_[max(v - 5, 0) : v + 6, max(u - 5, 0) : u + 6]
            d = (shown[win] - hidden[win]).reshape(-1, 3).astype(float)
            towards = (c - hidden[win].reshape(-1, 3)).astype(float)
            big = np.linalg.norm(d, axis=1) > 20
            cos = np.einsum("ij,ij->i", d, towards) / (
                np.linalg.norm(d, axis=1) * np.linalg.norm(towards, axis=1) + 1e-9
            )
            found += bool(np.any(big & (cos > 0.85)))
        return found

    # the scene's line counts the ellipsoids the server sent; on a loaded machine the
    # browser draws the last of them a few frames later
    studio.wait(coloured, lambda found: found >= 0.8 * n, timeout=30, period=0.5)


def _type_time(page: Any, box: Any, at: float, tries: int = 3) -> str:
    """Type ``at`` into the slider's number box and press Enter; the preview line once
    it says ``t = at``. Typed again, key by key after clearing the box, when the line
    does not follow within 10 s: on a loaded machine the box now and then shows the
    value while the studio never got it (seen in 3 of 9 suite runs; the cause is not
    found), and filling in the same text again sends nothing (the input's value does
    not change), so the retry types it as a user would."""
    pattern = rf"preview plug: t = {at:.2f} s"
    for attempt in range(1, tries + 1):
        if attempt == 1:
            box.fill(f"{at}")
        else:
            box.fill("")
            box.press_sequentially(f"{at}", delay=80)
        box.press("Enter")
        try:
            return _wait_text(page, pattern, timeout=10)
        except AssertionError:
            if attempt == tries:
                shown = page.get_by_text(re.compile(r"preview plug:")).all_inner_texts()
                raise AssertionError(
                    f"typed {at} {tries} times; the box holds {box.input_value()!r}, "
                    f"the panel says {shown}"
                ) from None
    raise AssertionError("unreachable")


def test_the_time_slider_moves_the_preview_plug_along_the_reference(
    studio: Studio, new_page: Any, artifacts: Path, home: dict[str, Any]
) -> None:
    model_id = _ready_model(studio)
    ref = studio.http.get(f"/api/models/{model_id}", params={"rate_hz": 200}).json()["reference"]
    t, position = np.array(ref["t"]), np.array(ref["position"])
    page = _open(new_page, studio)
    _wait_text(page, r"Control: you")
    _select(page, "Model", f"model {model_id}")
    page.get_by_role("button", name="Show tube").click()
    _wait_text(page, rf"preview plug: t = 0.00 s of {t[-1]:.2f} s", timeout=30)
    label = page.locator("label", has_text="Reference t [s]")
    slider_id = label.get_attribute("for")
    box = page.locator(f"xpath=//div[@id='{slider_id}']/following-sibling::div//input")
    for fraction in (0.35, 0.8):
        at = round(fraction * float(t[-1]), 2)
        line = _type_time(page, box, at)
        m = re.search(r"at \(([^)]*)\) mm", line)
        assert m, line
        drawn = np.array(m.group(1).split(","), float) * 1e-3
        np.testing.assert_allclose(drawn, reference_at(t, position, at), atol=3e-4)
    _pixels(page, artifacts, "preview-plug")
