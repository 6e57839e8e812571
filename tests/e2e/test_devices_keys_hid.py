"""Teaching with the keyboard and with a SpaceMouse (WebHID) from the studio page, in
Chromium, against a real studio: the same checks as the gamepad's (a scaled move by
speed x time, the clutch, a full insertion that latches, is saved and learns). The
SpaceMouse is a scripted ``navigator.hid`` device that emits 3Dconnexion input
reports (id 1: translation, three int16 LE; id 3: the buttons' bitmask).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from tests.e2e.conftest import Studio
from tests.e2e.teaching import (
    SPEED,
    check_scaled_move,
    device_page,
    insert_and_record,
    learns,
    live,
    passes,
    reset_home,
    tap,
    target,
    teacher,
    wait_held,
)

FULL = 350  # raw SpaceMouse counts at full deflection


def _now(page: Any) -> float:
    return page.evaluate("performance.now()")


def test_the_keyboard_moves_fine_and_inserts(
    studio: Studio, new_page: Callable[..., Any], home: dict[str, Any]
) -> None:
    page = device_page(new_page, studio)
    page.locator("body").click(position={"x": 5, "y": 5})
    kb = page.keyboard
    for _ in range(4):  # ] steps the scale up: 1 -> 1.2
        tap(page, lambda: kb.down("BracketRight"), lambda: kb.up("BracketRight"))
    studio.wait(lambda: live(studio)["scale"], lambda s: abs(s - 1.2) < 1e-9, timeout=5)
    page.wait_for_function("document.querySelector('#teach-scale-value').textContent === '×1.20'")
    engaged = "#teach-devices [data-kind='keyboard'][data-engaged='1']"

    def hold(key: str, shift: bool = False) -> tuple[Callable[[], float], Callable[[], float]]:
        def on() -> float:
            if shift:
                kb.down("Shift")
            kb.down(key)
            t_on = _now(page)
            page.wait_for_selector(engaged)  # the page shows the keyboard engaged
            return t_on

        def off() -> float:
            kb.up(key)
            if shift:
                kb.up("Shift")
            return _now(page)

        return on, off

    on, off = hold("KeyD")
    check_scaled_move(page, studio, on, off, axis=0, sign=1.0, scale=1.2)
    wait_held(page, False)  # let go of every key: released after the grace
    on, off = hold("KeyW", shift=True)  # Shift: a fifth of the speed
    check_scaled_move(page, studio, on, off, axis=1, sign=1.0, scale=1.2, speed=SPEED / 5)
    wait_held(page, False)
    page.wait_for_selector(engaged, state="detached")
    before = target(studio)
    passes(page, 16)  # 0.3 s of the page's loop
    assert np.allclose(target(studio), before, atol=1e-6)  # released: nothing moves
    kb.press("Escape")
    # (the W move above re-grabbed after a release: the target moved by exactly the scaled
    # handle travel along y, so the re-grab itself moved nothing)

    for _ in range(4):
        tap(page, lambda: kb.down("BracketLeft"), lambda: kb.up("BracketLeft"))
    studio.wait(lambda: live(studio)["scale"], lambda s: abs(s - 1.0) < 1e-9, timeout=5)
    page.evaluate("window.lfdTeach.handle = [0, 0, 0]")
    reset_home(studio)
    demo = insert_and_record(
        page, studio, lambda: kb.press("KeyR"), lambda: kb.down("KeyQ"), lambda: kb.up("KeyQ")
    )
    assert demo["source"] == "keyboard" and demo["success"], demo
    page.wait_for_function("document.querySelector('#teach-force').textContent.includes('latched')")
    help_card = page.text_content("#teach-panel .help-card") or ""
    for line in ("Gamepad", "hold RB", "SpaceMouse", "Keyboard", "W/S", "Shift fine"):
        assert line in help_card, help_card
    assert learns(studio, demo)["status"] == "ready"
    assert not page.errors, page.errors  # no gamepad, so no rumble: nothing failed


def test_a_spacemouse_over_webhid_moves_and_inserts(
    studio: Studio, new_page: Callable[..., Any], home: dict[str, Any]
) -> None:
    page = device_page(new_page, studio)
    page.click("#hid-connect")  # WebHID needs the user's gesture
    page.wait_for_selector("#teach-devices [data-kind='spacemouse'][data-connected='1']")
    hid = "window.__hid"

    def button(mask: int) -> None:
        page.evaluate(f"{hid}.buttons({mask})")

    def toggle_engage() -> None:
        tap(page, lambda: button(1), lambda: button(0))

    def axes(x: int, y: int, z: int) -> Callable[[], float]:
        return lambda: page.evaluate(f"{hid}.translate({x}, {y}, {z})")

    toggle_engage()
    wait_held(page)
    page.wait_for_selector("#teach-devices [data-kind='spacemouse'][data-engaged='1']")
    # the cap pushed right is +x; pushed away from the operator (raw -y) is +y
    check_scaled_move(page, studio, axes(FULL, 0, 0), axes(0, 0, 0), axis=0, sign=1.0, scale=1.0)
    check_scaled_move(page, studio, axes(0, -FULL, 0), axes(0, 0, 0), axis=1, sign=1.0, scale=1.0)
    toggle_engage()  # the clutch: let go, push, engage again: nothing moves
    wait_held(page, False)
    before = target(studio)
    axes(-FULL, 0, 0)()
    passes(page, 16)  # the loop read the push, 0.3 s of it, while let go
    axes(0, 0, 0)()
    toggle_engage()
    wait_held(page)
    passes(page, 11)  # 0.2 s of the loop engaged again
    assert np.allclose(target(studio), before, atol=1e-6)
    toggle_engage()
    wait_held(page, False)

    reset_home(studio)

    def down() -> None:
        toggle_engage()
        wait_held(page)
        axes(0, 0, FULL)()  # pressed down: -z

    def stop() -> None:
        axes(0, 0, 0)()
        toggle_engage()

    demo = insert_and_record(
        page, studio, lambda: tap(page, lambda: button(2), lambda: button(0)), down, stop
    )
    assert demo["source"] == "spacemouse" and demo["success"], demo
    assert learns(studio, demo)["status"] == "ready"
    assert teacher(page, "t.stats()")["moves"] > 0
    assert not page.errors, page.errors
