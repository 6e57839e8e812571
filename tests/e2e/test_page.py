"""The studio page at ``/`` in Chromium, against a real ``serve --lite`` process.

The page lists the sample session's demonstrations, embeds the viser view (which
renders the cell), learns a model from the selected demonstrations and shows its
quality report, executes it under a 1 mm 1 Hz fixture vibration in real time and
shows the outcome, and shows the API's error ``detail`` for bad input. Each test
saves screenshots with :func:`shot` (paths in the run log).
"""

from __future__ import annotations

import io
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from PIL import Image, ImageStat

from tests.e2e.conftest import Studio, shot, without_viewer
from tests.support import wait_for

SAMPLE = [f"scripted seed {i}" for i in range(6)]
VIBRATION = {"kind": "vibration", "amplitude_mm": 1.0, "frequency_hz": 1.0}


def _open(
    new_page: Callable[..., Any], studio: Studio, *, viewer: bool = False
) -> tuple[Any, list[str]]:
    """A fresh page on the studio, once its first loads are done; and its script errors.
    The embedded 3-D view is loaded only with ``viewer`` (:func:`without_viewer`)."""
    page = new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    if not viewer:
        without_viewer(page, studio)
    page.goto(studio.url + "/", wait_until="domcontentloaded")
    page.wait_for_selector("body[data-ready='1']")
    return page, errors


def _sample_demos(studio: Studio) -> list[dict[str, Any]]:
    demos = studio.http.get("/api/demos", params={"session": "sample"}).json()
    return [d for d in demos if d["name"] in SAMPLE]


def _ready_model(studio: Studio) -> int:
    """A ready model of the sample session (learned through REST if there is none)."""
    models = studio.http.get("/api/models", params={"session": "sample"}).json()
    ready = [m for m in models if m["status"] == "ready"]
    if ready:
        return ready[-1]["id"]
    ids = [d["id"] for d in _sample_demos(studio)]
    r = studio.http.post("/api/models", json={"demo_ids": ids}, params={"wait": "true"})
    assert r.status_code == 201, r.text
    return r.json()["id"]


def _center_stddev(png: bytes) -> float:
    """Grey-level standard deviation of the central half (each way) of a screenshot."""
    img = Image.open(io.BytesIO(png)).convert("L")
    w, h = img.size
    return ImageStat.Stat(img.crop((w // 4, h // 4, 3 * w // 4, 3 * h // 4))).stddev[0]


def _chart(page: Any, selector: str, *, attr: str = "points") -> dict[str, Any]:
    """What the uPlot chart under ``selector`` shows, from its host's data attributes
    (static/js/charts.js, phasechart.js): ``chart`` (its kind), ``series`` (labels of the
    series drawn), ``points``, ``bands`` (labels of the series with a ±2σ band), ``markers``
    (event labels), ``bars`` (bar segments uPlot drew); waits until ``attr`` is set."""
    page.wait_for_function(
        "([s, a]) => document.querySelector(s)?.dataset[a] !== undefined", arg=[selector, attr]
    )
    raw = page.eval_on_selector(selector, "e => ({...e.dataset})")
    out: dict[str, Any] = {"chart": raw["chart"]}
    for key in ("series", "bands", "markers"):
        if key in raw:
            out[key] = json.loads(raw[key])
    for key in ("points", "bars"):
        if key in raw:
            out[key] = int(raw[key])
    return out


def _canvas_inked(page: Any, selector: str) -> int:
    """Pixels of the canvas under ``selector`` that are drawn (not transparent)."""
    return page.eval_on_selector(
        selector,
        """c => {
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
            let n = 0;
            for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
            return n;
        }""",
    )


def test_page_lists_the_sample_demonstrations(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    assert studio.http.get("/static/style.css").status_code == 200
    page, errors = _open(new_page, studio)
    listed = studio.http.get("/api/demos", params={"session": "sample"}).json()
    rows = page.locator("#demos-table tbody tr")
    assert rows.count() == len(listed)
    names = rows.locator("td.name").all_inner_texts()
    for name in SAMPLE:
        assert any(n.startswith(name + " ") for n in names), (name, names)
    first = _sample_demos(studio)[0]
    row = page.locator(f"#demos-table tbody tr[data-id='{first['id']}']")
    assert f"{first['duration_s']:.2f}" in row.inner_text()
    assert row.locator("a", has_text="CSV").get_attribute("href") == (
        f"/api/demos/{first['id']}/data?format=csv"
    )
    csv = studio.http.get(f"/api/demos/{first['id']}/data", params={"format": "csv"})
    assert csv.headers["content-type"].startswith("text/csv")

    row.locator("td.name").click()
    page.wait_for_selector("#demo-plot canvas")
    page.wait_for_function("document.querySelector('#demo-plot canvas').width > 0")
    chart = _chart(page, "#demo-plot")
    assert chart == {
        "chart": "line",
        "series": ["Fx", "Fy", "Fz"],
        "points": first["samples"],
        "bands": [],
        "markers": [],
    }
    assert _canvas_inked(page, "#demo-plot canvas") > 2000
    assert "scripted seed 0" in page.locator("#demo-plot-title").inner_text()
    shot(page, artifacts, "page_demonstrations")
    assert errors == []


def test_embedded_viewer_renders_the_cell(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    page, errors = _open(new_page, studio, viewer=True)
    frame = page.locator("#viewer")
    src = frame.get_attribute("src")  # the viewer, its websocket on /embed/<the page's seat>
    seat = page.evaluate("window.lfdTeach.seat")
    assert src.startswith(studio.viser_url.rstrip("/")) and src.endswith(f"/embed/{seat}"), src
    box = frame.bounding_box()
    assert box is not None and box["width"] >= 0.55 * 1400 and box["height"] >= 700, box
    page.frame_locator("#viewer").locator("canvas").first.wait_for(timeout=90_000)
    viewer = frame.element_handle().content_frame()
    assert viewer is not None
    pngs = [b""]

    def spread() -> float:
        # only the 3-D canvas counts: viser's own panels must not make the centre vary
        viewer.evaluate(_SCENE_ONLY, True)
        pngs[0] = frame.screenshot()
        viewer.evaluate(_SCENE_ONLY, False)
        return _center_stddev(pngs[0])

    try:
        wait_for(
            spread,
            lambda s: s > 12.0,
            timeout=90.0,
            period=1.0,
            what="the 3D view's centre to vary (grey-level stddev over 12)",
        )
    finally:
        (artifacts / "page_viewer_scene_only.png").write_bytes(pngs[0])
        shot(page, artifacts, "page_viewer")
    # embedded, viser's panel starts collapsed to its title bar: the view is free
    viewer.get_by_text("LfD Studio").first.wait_for()
    time.sleep(1.0)  # time passes on purpose: the panel must stay collapsed through it
    assert not viewer.get_by_role("button", name="Take control").is_visible()
    page.click("#viewer-wide")  # the view across the page, the panels below
    page.wait_for_function("document.querySelector('.layout').classList.contains('wide')")
    wide = frame.bounding_box()
    assert wide is not None and wide["width"] >= 0.95 * (1400 - 32), wide
    shot(page, artifacts, "page_viewer_full_width")
    page.click("#viewer-wide")
    assert errors == []


#: In the viser frame: show only its largest canvas (the 3-D scene) or everything again.
_SCENE_ONLY = """on => {
    let style = document.getElementById('e2e-scene-only');
    if (!on) { if (style) style.remove(); return; }
    const big = [...document.querySelectorAll('canvas')]
        .reduce((a, c) => (c.width * c.height > a.width * a.height ? c : a));
    big.dataset.e2eScene = '1';
    style = style || document.head.appendChild(document.createElement('style'));
    style.id = 'e2e-scene-only';
    style.textContent = '* { visibility: hidden !important; } '
        + 'canvas[data-e2e-scene] { visibility: visible !important; }';
}"""


def test_learning_from_the_page_shows_the_quality_report(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    before = {m["id"] for m in studio.http.get("/api/models").json()}
    page, errors = _open(new_page, studio)
    for name in SAMPLE:
        page.get_by_label(f"select {name}", exact=True).check()
    assert page.locator("#learn-selection").inner_text() == "6 demonstrations selected"
    page.fill("#learn-clusters", "10")
    page.fill("#learn-components", "12")
    page.click("#learn-btn")
    page.wait_for_selector("#learn-progress .progress", state="attached")
    page.wait_for_selector("#quality-report", timeout=120_000)

    new = [m for m in studio.http.get("/api/models").json() if m["id"] not in before]
    assert len(new) == 1 and new[0]["status"] == "ready"
    model = new[0]
    assert sorted(model["demo_ids"]) == sorted(d["id"] for d in _sample_demos(studio))
    report = page.locator("#quality-report").inner_text()
    mean_mm = model["quality"]["mean_rms_position_error_m"] * 1e3
    assert f"{mean_mm:.2f} mm" in report
    assert page.locator("#model-detail h3").inner_text() == f"Model #{model['id']}"
    assert page.locator("#quality-table tbody tr").count() == 6
    # the expected force along the reference, each axis with its ±2σ band
    ref = _chart(page, "#reference-plot")
    assert ref["series"] == ["Fx", "Fy", "Fz"] and ref["bands"] == ["Fx", "Fy", "Fz"]
    assert ref["points"] > 50
    assert _canvas_inked(page, "#reference-plot canvas") > 2000
    # the per-phase chart: one bar segment per demonstration and phase it spent time in
    durations = model["quality"]["phase_durations_s"]
    assert len(durations) == 6 and all(len(r) == 10 for r in durations)
    spent = sum(1 for r in durations for v in r if v > 0)
    stacked = _chart(page, "#phase-chart .chart-host", attr="bars")
    assert stacked["chart"] == "phase-stacked"
    assert stacked["series"] == [str(k + 1) for k in range(10)]
    assert stacked["bars"] == spent
    page.locator("#phase-chart").scroll_into_view_if_needed()
    shot(page, artifacts, "page_model_quality")
    page.get_by_role("button", name="per phase").click()
    page.wait_for_selector("#phase-chart .chart-host[data-chart='phase-grouped'][data-bars]")
    grouped = _chart(page, "#phase-chart .chart-host", attr="bars")
    names = {d["id"]: d["name"] for d in _sample_demos(studio)}
    assert grouped["series"] == [names[i] for i in model["demo_ids"]]
    assert grouped["bars"] == 6 * 10  # a bar per demonstration in each phase's group
    assert page.locator("#phase-chart .phase-key").count() == 10
    assert page.locator(f"#run-model option[value='{model['id']}']").count() == 1
    assert errors == []


def test_execute_under_vibration_shows_the_outcome(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    model_id = _ready_model(studio)
    page, errors = _open(new_page, studio)
    page.select_option("#run-model", str(model_id))
    page.check("input[name='dist'][value='vibration']")
    page.fill("#vib-amp", "1")
    page.fill("#vib-freq", "1")
    assert page.is_checked("#run-admittance") and page.is_checked("#run-realtime")
    page.click("#run-btn")
    page.wait_for_selector("#run-view .progress")
    page.locator("#runs-panel").scroll_into_view_if_needed()
    page.wait_for_function(
        "document.querySelector('#run-status')?.textContent === 'running'", timeout=30_000
    )
    shot(page, artifacts, "page_run_live")
    page.wait_for_selector("#run-outcome", timeout=120_000)

    run = studio.http.get("/api/runs", params={"session": "sample"}).json()[-1]
    assert run["params"]["disturbance"] == {**VIBRATION, "shift_mm": 0.0}
    assert run["params"]["realtime"] is True and run["params"]["admittance"] is True
    assert run["status"] == "succeeded", run["outcome"]
    assert page.locator("#run-outcome").inner_text() == "success"
    facts = page.locator("#run-view .facts").inner_text()
    assert f"{run['outcome']['peak_force_n']:.2f} N" in facts
    events = page.locator("#run-events li").all_inner_texts()
    assert any("disturbance" in e for e in events) and any("success" in e for e in events)
    page.wait_for_function("document.querySelector('#run-force-plot canvas')?.width > 0")
    detail = studio.http.get(f"/api/runs/{run['id']}").json()
    samples = len(detail["traces"]["t"])
    force = _chart(page, "#run-force-plot")
    assert force["series"] == ["Fx", "Fy", "Fz", "Fx exp", "Fy exp", "Fz exp"]
    assert force["points"] == samples
    kinds = [e["kind"] for e in detail["events"] if e["kind"] != "classification"]
    assert force["markers"] == kinds and {"disturbance", "success"} <= set(kinds)
    # each marker drawn over the plot (the last one, success, at the trace's end)
    assert page.locator("#run-force-plot .chart-marker").count() == len(kinds)
    depth = _chart(page, "#run-depth-plot")
    assert depth["series"] == ["depth", "fixture Y"] and depth["markers"] == kinds
    assert _canvas_inked(page, "#run-force-plot canvas") > 2000
    page.locator("#run-view .plot-box").first.scroll_into_view_if_needed()
    shot(page, artifacts, "page_run_outcome")
    # the run ended, so did its vibration: the top bar says the fixture is at rest
    page.wait_for_function(
        "document.querySelector('#fixture-text').textContent === 'fixture: at rest'",
        timeout=10_000,
    )
    assert studio.http.get("/api/fixture").json()["kind"] == "none"
    assert errors == []


def test_a_kept_vibration_shows_in_the_top_bar_and_stops_from_there(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    model_id = _ready_model(studio)
    page, errors = _open(new_page, studio)
    vib = {"kind": "vibration", "amplitude_mm": 0.6, "frequency_hz": 1.3}
    body = {"model_id": model_id, "disturbance": vib, "keep_disturbance": True}
    r = studio.http.post("/api/runs", json=body)
    assert r.status_code in (201, 202), r.text
    studio.wait(
        lambda: studio.http.get(f"/api/runs/{r.json()['id']}", params={"traces": False}).json(),
        lambda run: not run["active"],
        timeout=120,
    )
    text = page.locator("#fixture-text")
    page.wait_for_function(
        "document.querySelector('#fixture-text').textContent.includes('kept after the run')",
        timeout=10_000,
    )
    assert text.inner_text() == "fixture: vibrating 0.6 mm at 1.30 Hz · kept after the run"
    shot(page, artifacts, "page_fixture_kept")
    page.click("#fixture-stop")
    page.wait_for_function(
        "document.querySelector('#fixture-text').textContent === 'fixture: at rest'",
        timeout=15_000,
    )
    assert page.locator("#fixture-stop").is_hidden()
    assert studio.http.get("/api/fixture").json()["kind"] == "none"
    assert errors == []


def test_bad_input_shows_the_api_detail(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path
) -> None:
    model_id = _ready_model(studio)
    runs_before = len(studio.http.get("/api/runs").json())
    bad = {"model_id": model_id, "disturbance": {**VIBRATION, "amplitude_mm": 9}}  # as JS sends it
    expected = studio.http.post("/api/runs", json=bad)
    assert expected.status_code == 422
    detail = expected.json()["detail"]
    assert "amplitude_mm" in detail

    page, errors = _open(new_page, studio)
    page.select_option("#run-model", str(model_id))
    page.check("input[name='dist'][value='vibration']")
    page.fill("#vib-amp", "9")
    page.fill("#vib-freq", "1")
    page.click("#run-btn")
    slot = page.locator("#runs-error")
    slot.wait_for(state="visible")
    assert detail in slot.inner_text()
    assert slot.locator(".error-meta").inner_text() == "422 invalid_request"
    assert len(studio.http.get("/api/runs").json()) == runs_before
    slot.scroll_into_view_if_needed()
    shot(page, artifacts, "page_error_vibration_9mm")

    # a taken session name: the conflict's detail in the session bar
    page.fill("#session-name", "sample")
    page.click("#session-create button")
    top = page.locator("#session-error")
    top.wait_for(state="visible")
    assert "already exists" in top.inner_text() and "409" in top.inner_text()
    assert errors == []
