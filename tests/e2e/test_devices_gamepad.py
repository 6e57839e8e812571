"""Teaching with a gamepad from the studio page, in Chromium, against a real studio.

The pad is scripted (:mod:`app.commands._scripted_devices`): the test sets its axes and
buttons, its ``vibrationActuator`` records the effects the page plays. Held RB moves the
TCP target by scale times the handle's travel; the clutch (release, re-grab) does not
move it; a full insertion taught with the pad latches, is saved and learns, and the
rumble rises as the plug is pressed into the jack, with a strong pulse at the click; a
second page's pad cannot move the robot while the first holds control.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from tests.e2e.conftest import Studio
from tests.e2e.teaching import (
    check_scaled_move,
    device_page,
    insert_and_record,
    learns,
    live,
    pad,
    passes,
    tap,
    target,
    teacher,
    wait_held,
)

RB, A, B, DPAD_UP, DPAD_DOWN = 5, 0, 1, 12, 13


def test_held_rb_moves_the_target_at_the_scale_and_the_clutch_holds_it(
    studio: Studio, new_page: Callable[..., Any], home: dict[str, Any]
) -> None:
    page = device_page(new_page, studio)
    page.evaluate("window.__pad.connect()")
    page.wait_for_selector("#teach-devices [data-kind='gamepad'][data-connected='1']")
    for _ in range(10):  # the d-pad steps the scale through the slider's steps: 1 -> 0.5
        tap(
            page,
            lambda: pad(page, buttons={DPAD_DOWN: 1}),
            lambda: pad(page, buttons={DPAD_DOWN: 0}),
        )
    studio.wait(lambda: live(studio)["scale"], lambda s: abs(s - 0.5) < 1e-9, timeout=5)
    tap(page, lambda: pad(page, buttons={DPAD_UP: 1}), lambda: pad(page, buttons={DPAD_UP: 0}))
    studio.wait(lambda: live(studio)["scale"], lambda s: abs(s - 0.55) < 1e-9, timeout=5)
    scale = 0.55

    pad(page, buttons={RB: 1})
    wait_held(page)
    page.wait_for_selector("#teach-devices [data-kind='gamepad'][data-engaged='1']")
    check_scaled_move(
        page,
        studio,
        lambda: pad(page, axes={0: 1.0}),
        lambda: pad(page, axes={0: 0.0}),
        axis=0,
        sign=1.0,
        scale=scale,
    )
    # stick up is +y (axes[1] negative); a push inside the dead zone does nothing
    check_scaled_move(
        page,
        studio,
        lambda: pad(page, axes={1: -1.0}),
        lambda: pad(page, axes={1: 0.0}),
        axis=1,
        sign=1.0,
        scale=scale,
    )
    before = target(studio)
    passes(page, 16)  # 0.3 s of the page's loop
    pad(page, axes={3: 0.09})
    passes(page, 16)  # the loop read the push inside the dead zone, 0.3 s of it
    pad(page, axes={3: 0.0})
    assert np.allclose(target(studio), before, atol=1e-6)

    # the clutch: let go, push (nothing moves), re-grab (nothing jumps), and move again
    pad(page, buttons={RB: 0})
    wait_held(page, False)
    assert not live(studio)["held"]
    before = target(studio)
    pad(page, axes={0: -1.0})
    passes(page, 21)  # the loop read the push, 0.4 s of it, while let go
    pad(page, axes={0: 0.0}, buttons={RB: 1})
    wait_held(page)
    passes(page, 11)  # 0.2 s of the loop held again
    assert np.allclose(target(studio), before, atol=1e-6), (target(studio), before)
    # right stick down is -z, and B lets go while RB is still held
    check_scaled_move(
        page,
        studio,
        lambda: pad(page, axes={3: 1.0}),
        lambda: pad(page, axes={3: 0.0}),
        axis=2,
        sign=-1.0,
        scale=scale,
    )
    pad(page, buttons={B: 1})
    wait_held(page, False)
    pad(page, buttons={B: 0, RB: 0})
    calls = page.evaluate("window.__pad.calls")
    assert all(c.get("weakMagnitude", 0) < 0.2 for c in calls), calls  # free motion: quiet
    stats = teacher(page, "t.stats()")
    assert stats["moves"] >= 30 * 1.5, stats  # >= 30 updates a second while held
    assert not page.errors, page.errors


def test_a_gamepad_insertion_latches_rumbles_and_learns(
    studio: Studio, new_page: Callable[..., Any], home: dict[str, Any]
) -> None:
    page = device_page(new_page, studio)
    page.evaluate("window.__pad.connect()")
    page.wait_for_selector("#teach-devices [data-kind='gamepad'][data-connected='1']")

    def record() -> None:
        tap(page, lambda: pad(page, buttons={A: 1}), lambda: pad(page, buttons={A: 0}))

    down_at: list[float] = []

    def down() -> None:
        pad(page, buttons={RB: 1})
        wait_held(page)
        down_at.append(pad(page, axes={3: 1.0}))

    def stop() -> None:
        pad(page, axes={3: 0.0}, buttons={RB: 0})

    t0 = page.evaluate("performance.now()")
    demo = insert_and_record(page, studio, record, down, stop, press_s=0.4)
    assert demo["source"] == "gamepad" and demo["success"], demo
    calls = [c for c in page.evaluate("window.__pad.calls") if c["t"] >= t0]
    latch_at = teacher(page, "t.latchAt")
    pulses = [c["t"] for c in calls if c.get("strongMagnitude", 0) >= 1.0]
    # one at the click (a force warning may pulse too: the latch's force peak precedes it)
    assert any(0 <= p - latch_at < 5 for p in pulses), (pulses, latch_at)
    levels = [c for c in calls if c.get("strongMagnitude", 1) == 0]
    free = [c["weakMagnitude"] for c in levels if c["t"] < down_at[0] + 800]  # 60 mm up
    after = [c["weakMagnitude"] for c in levels if c["t"] > latch_at]
    assert max(free, default=0.0) < 0.1, free  # at rest and in free descent: quiet
    assert after and max(after) >= 0.5, after  # the seated plug pressed into the jack
    peak = after.index(max(after))
    assert peak > 0 and after[0] < max(after), after  # rising with the force
    assert teacher(page, "t.stats()")["input_to_target_ms"]["count"] >= 1
    model = learns(studio, demo)
    assert model["status"] == "ready"
    assert not page.errors, page.errors


def test_a_second_page_cannot_move_the_robot_while_the_first_holds_control(
    studio: Studio, new_page: Callable[..., Any], home: dict[str, Any]
) -> None:
    first, second = device_page(new_page, studio), device_page(new_page, studio)
    for page in (first, second):
        page.evaluate("window.__pad.connect()")
    pad(first, buttons={RB: 1})
    wait_held(first)
    before = target(studio)
    pad(second, buttons={RB: 1}, axes={0: 1.0})
    second.wait_for_function(
        "window.lfdTeach.control.holder !== null && !window.lfdTeach.control.yours"
    )
    passes(second, 26)  # the second page's loop ran 0.5 s with its push
    assert np.allclose(target(studio), before, atol=1e-6)
    assert not teacher(second, "t.held")
    seat = teacher(first, "t.seat")
    second.wait_for_function(
        f"document.querySelector('#teach-control').textContent.includes('{seat[:4]}')"
    )
    assert "409" in second.inner_text("#teach-error")
    pad(second, buttons={RB: 0}, axes={0: 0.0})
    pad(first, buttons={RB: 0})
    wait_held(first, False)
    passes(first, 4)
