"""Moving the jack from the studio page, in Chromium against a real ``serve --lite``.

The page's pose fields move the jack (a bad value shows the API's 422 detail; the top
bar shows the pose). Demonstrations synthesised at poses around it (the page's
synthesis form) teach a task-parameterised model: the models list says so and that
the live pose lies inside the taught range, and says "outside" when the jack leaves
that range. Executed in real time at the moved jack, the model inserts (the page
shows success) while the pose fields are disabled. In the viser view (its own tab;
the page's embedded view is not loaded, so that its software WebGL leaves the CPU to
the studio) the panel's model line says where the model was taught, the close-up
frames the moved jack, and the tube is drawn at it: the scene line reports where the
tube's scene node ends, which must be in the moved jack's mouth. The jack goes back
to its default pose through the viser panel's "Default pose" button.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from app.skill_io import skill_from_bytes
from app.viewer.camera import preset
from tests.e2e.conftest import Studio, open_studio_page, shot
from tests.e2e.test_viewer import _open as _open_viewer
from tests.e2e.test_viewer import _select, _wait_text

SESSION = "jack-poses"
MOVED = {"x_mm": 20.0, "y_mm": -15.0, "yaw_deg": 10.0}
#: Taught around the moved pose, its corners +-20 mm (x), +-15 mm (y), +-10 deg apart.
TAUGHT = "0,0,0; 40,-30,20; 40,0,0; 0,-30,20"
OUTSIDE = {"x_mm": -40.0, "y_mm": 30.0, "yaw_deg": -20.0}
_END = re.compile(r"tube: \d+ ellipsoids ending at \(([^)]*)\) mm")


def _apply(page: Any, pose: Mapping[str, float]) -> None:
    page.fill("#pose-x", f"{pose['x_mm']:g}")
    page.fill("#pose-y", f"{pose['y_mm']:g}")
    page.fill("#pose-yaw", f"{pose['yaw_deg']:g}")
    page.click("#pose-apply")


def _top_bar(page: Any, text: str) -> None:
    page.wait_for_function(
        "t => document.querySelector('#fixture-pose').textContent === t", arg=text
    )


def _badge(page: Any, selector: str, inside: bool) -> str:
    """Wait for the inside/outside badge under ``selector``; its text."""
    sel = f"{selector} .pose-badge.{'inside' if inside else 'outside'}"
    page.wait_for_selector(sel, timeout=15_000)
    return page.locator(sel).first.inner_text()


def test_the_jack_moves_from_the_page_and_a_model_taught_around_it_inserts_there(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path, home: dict[str, Any]
) -> None:
    try:
        _page_part(studio, new_page, artifacts)
        _viewer_part(studio, new_page, artifacts)
    finally:
        studio.http.put("/api/fixture", json={})  # the other tests assume the default pose


def _page_part(studio: Studio, new_page: Callable[..., Any], artifacts: Path) -> None:
    # the 3-D view is checked in its own tab below: here its software-WebGL rendering
    # would only take the CPU the studio's synthesis, learning and run need
    page, errors = open_studio_page(new_page, studio)
    assert page.locator("#fixture-pose").inner_text() == "jack: default pose"
    rng = page.locator("#pose-range").inner_text()
    assert "±60 mm" in rng and "±30°" in rng, rng
    # out of range: the API's detail, the jack stays
    bad = {"x_mm": 70, "y_mm": -15, "yaw_deg": 10}  # as the page sends it
    expected = studio.http.put("/api/fixture", json=bad)
    assert expected.status_code == 422
    _apply(page, bad)
    slot = page.locator("#pose-error")
    slot.wait_for(state="visible")
    assert expected.json()["detail"] in slot.inner_text() and "-60 to 60" in slot.inner_text()
    assert slot.locator(".error-meta").inner_text() == "422 invalid_request"
    assert studio.http.get("/api/fixture").json()["default"] is True

    _apply(page, MOVED)
    _top_bar(page, "jack: x +20.0 mm, y −15.0 mm, yaw +10.0°")
    fx = studio.http.get("/api/fixture").json()
    assert {k: fx[k] for k in MOVED} == MOVED and page.locator("#pose-error").is_hidden()
    assert studio.http.get("/api/state").json()["fixture_pose"] == MOVED

    # teach around it, in a session of its own: synthesise at four poses, learn
    page.fill("#session-name", SESSION)
    page.click("#session-create button")
    page.wait_for_function(
        "s => document.querySelector('#session-select').value === s", arg=SESSION
    )
    page.fill("#synth-count", "4")
    page.fill("#synth-poses", TAUGHT)
    page.click("#synth-btn")
    page.wait_for_function(
        "document.querySelectorAll('#demos-table tbody tr').length === 4", timeout=60_000
    )
    page.check("#demos-all")
    page.click("#learn-btn")
    page.wait_for_selector("#quality-report", timeout=120_000)
    model = studio.http.get("/api/models", params={"session": SESSION}).json()[-1]
    assert model["status"] == "ready" and model["poses"]["task_parameterised"] is True
    assert model["poses"]["live_inside"] is True
    row = f"#models-table tbody tr[data-id='{model['id']}']"
    assert _badge(page, row, inside=True) == "inside the taught range"
    assert "4 poses" in page.locator(row).inner_text()
    assert "task-parameterised" in page.locator(row).inner_text()
    card = page.locator("#model-poses").inner_text()
    assert "task-parameterised" in card and "taught at 4 poses" in card, card
    assert "x +0.0…+40.0 mm, y −30.0…+0.0 mm, yaw +0.0…+20.0°" in card, card

    # outside that range: the list, the card and the run form say so
    _apply(page, OUTSIDE)
    _top_bar(page, "jack: x −40.0 mm, y +30.0 mm, yaw −20.0°")
    assert _badge(page, row, inside=False) == "outside the taught range"
    assert _badge(page, "#model-poses", inside=False) == "live pose outside the taught range"
    page.select_option("#run-model", str(model["id"]))
    assert _badge(page, "#run-pose", inside=False) == "live pose outside the taught range"
    page.locator("#models-panel").scroll_into_view_if_needed()
    shot(page, artifacts, "pose_outside_the_taught_range")

    # back inside, execute in real time: success, and no moving the jack meanwhile
    _apply(page, MOVED)
    _top_bar(page, "jack: x +20.0 mm, y −15.0 mm, yaw +10.0°")
    assert _badge(page, "#run-pose", inside=True) == "live pose inside the taught range"
    _skill_download(page, model["id"], artifacts)
    page.check("input[name='dist'][value='none']")
    assert page.is_checked("#run-admittance") and page.is_checked("#run-realtime")
    page.click("#run-btn")
    page.wait_for_function(
        "document.querySelector('#run-status')?.textContent === 'running'", timeout=30_000
    )
    page.wait_for_function("document.querySelector('#pose-fields').disabled", timeout=10_000)
    assert "A run is executing" in page.locator("#pose-busy").inner_text()
    assert page.locator("#pose-apply").is_disabled()
    shot(page, artifacts, "pose_run_live")
    page.wait_for_selector("#run-outcome", timeout=120_000)
    run = studio.http.get("/api/runs", params={"session": SESSION}).json()[-1]
    assert run["model_id"] == model["id"] and run["params"]["realtime"] is True
    assert run["status"] == "succeeded", run["outcome"]
    assert page.locator("#run-outcome").inner_text() == "success"
    page.wait_for_function("!document.querySelector('#pose-fields').disabled", timeout=10_000)
    page.locator("#runs-panel").scroll_into_view_if_needed()
    shot(page, artifacts, "pose_run_success")
    assert errors == []


def _skill_download(page: Any, model_id: int, folder: Path) -> None:
    """The shown model's "Download skill": its skill file with the jack at the live pose."""
    with page.expect_download() as info:
        page.click("#skill-download-btn")
    download = info.value
    assert download.failure() is None and download.suggested_filename == f"skill_{model_id:04d}.npz"
    path = folder / download.suggested_filename
    download.save_as(str(path))
    skill = skill_from_bytes(path.read_bytes())
    assert skill.provenance["fixture_pose"] == MOVED and skill.provenance["model_id"] == model_id


def _viewer_part(studio: Studio, new_page: Callable[..., Any], artifacts: Path) -> None:
    fx = studio.http.get("/api/fixture").json()
    mouth = np.array(fx["mouth"])
    model_id = studio.http.get("/api/models", params={"session": SESSION}).json()[-1]["id"]
    page = _open_viewer(new_page, studio)
    _wait_text(page, r"Control: you")
    _select(page, "Session", SESSION)
    try:
        _wait_text(page, r"jack: x \+20\.0 mm, y −15\.0 mm, yaw \+10\.0°")
        _select(page, "Model", f"model {model_id}")
        line = _wait_text(page, rf"model {model_id} ready", timeout=30)
        assert "task-parameterised · live pose inside the taught range" in line, line
        page.get_by_role("button", name="Jack close-up", exact=True).click()
        page.get_by_role("button", name="Show tube").click()
        scene = _wait_text(page, r"Scene: .*tube: \d+ ellipsoids ending at", timeout=30)
        m = _END.search(scene)
        assert m, scene
        end = np.array(m.group(1).split(","), float) * 1e-3
        # the reference ends with the plug seated in the moved jack (15 mm deep)
        assert np.linalg.norm(end[:2] - mouth[:2]) < 1.5e-3, (end, mouth)
        assert mouth[2] - 0.02 < end[2] < mouth[2] - 0.008, (end, mouth)
        # the close-up frames the moved jack: the browser reports where its camera looks
        x, y, z = preset("jack", mouth).look_at * 1e3
        _wait_text(page, rf"camera: jack · looking at \({x:.1f}, {y:.1f}, {z:.1f}\) mm")
        page.mouse.move(30, 880)  # off the scene
        shot(page, artifacts, "pose_viewer_tube")
        page.get_by_role("button", name="Default pose").click()
        _wait_text(page, r"^jack: default pose", timeout=30)
        assert studio.http.get("/api/fixture").json()["default"] is True
    finally:  # the panel's view state is shared: leave it as the other tests expect it
        page.get_by_role("button", name="Hide tube").click()
        _select(page, "Session", "sample")
