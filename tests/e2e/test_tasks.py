"""Choosing a task on the page: a session created for another task shows it, and the
live cell (with its 3-D scene) is rebuilt for that task, as the studio's state says."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tests.e2e.conftest import Studio, open_studio_page, shot


def test_a_session_of_another_task_is_shown_and_rebuilds_the_live_cell(
    new_page: Callable[..., Any], studio: Studio, artifacts: Any
) -> None:
    page, errors = open_studio_page(new_page, studio)
    before = studio.http.get("/api/state").json()
    options = page.eval_on_selector_all("#session-task option", "os => os.map(o => o.value)")
    assert {"rj45", "usb_a", "peg_round_12"} <= set(options)
    label = page.text_content("#session-task option[value='peg_round_12']") or ""
    assert "11.98" in label and "12.2" in label  # the dimensions, in mm
    try:
        page.select_option("#session-task", "peg_round_12")
        page.fill("#session-name", "round pegs")
        page.click("#session-create button[type='submit']")
        page.wait_for_selector("#session-task-label[data-task='peg_round_12']")
        assert "⌀11.98" in (page.text_content("#session-task-label") or "")
        page.wait_for_selector("body[data-live-task='peg_round_12']")
        state = studio.wait(
            lambda: studio.http.get("/api/state").json(), lambda s: s["task"] == "peg_round_12"
        )
        assert state["scene_rebuilds"] == before["scene_rebuilds"] + 1
        sessions = {s["name"]: s for s in studio.http.get("/api/sessions").json()}
        assert sessions["round pegs"]["task"] == "peg_round_12"
        shot(page, artifacts, "task-session")
        page.select_option("#session-select", "sample")
        page.wait_for_selector("body[data-live-task='rj45']")
        assert studio.http.get("/api/state").json()["task"] == "rj45"
    finally:  # the package's other tests teach RJ45 in the live cell
        sample = studio.http.get("/api/sessions").json()[0]
        studio.http.post(f"/api/sessions/{sample['id']}/activate")
    assert not errors, errors
