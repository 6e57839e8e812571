"""Helpers of the teaching-device browser tests: a page with scripted devices, the live
state, pushing a device for a while, a full insertion and learning from it."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.commands._scripted_devices import SCRIPTED_DEVICES
from tests.e2e.conftest import Studio, without_viewer

#: The page's handle speed at full deflection [m/s] (static/js/teach.js SPEED).
SPEED = 0.05
#: The page's send interval [s] (static/js/teach.js SEND_MS).
SEND_S = 0.02


def device_page(new_page: Callable[..., Any], studio: Studio) -> Any:
    """A studio page (no 3-D view) with the scripted gamepad and SpaceMouse, ready."""
    page = new_page(1200, 800)
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.errors = errors
    page.add_init_script(SCRIPTED_DEVICES)
    without_viewer(page, studio)
    page.goto(studio.url + "/", wait_until="domcontentloaded")
    page.wait_for_selector("body[data-ready='1']")
    return page


def live(studio: Studio) -> dict[str, Any]:
    return studio.http.get("/api/state").json()


def target(studio: Studio) -> np.ndarray:
    return np.array(live(studio)["target"])


def reset_home(studio: Studio) -> None:
    """The arm back at home, at rest (the handle released)."""
    studio.http.post("/api/teach/reset")
    studio.wait(
        lambda: live(studio)["tcp_velocity"],
        lambda v: bool(np.linalg.norm(v[:3]) < 2e-3),
        timeout=20,
    )


def teacher(page: Any, expr: str) -> Any:
    """``expr`` evaluated with ``t`` the page's Teacher (static/js/teach.js)."""
    return page.evaluate(f"(() => {{ const t = window.lfdTeach; return {expr}; }})()")


def wait_held(page: Any, held: bool = True) -> None:
    page.wait_for_function(
        f"window.lfdTeach.held === {str(held).lower()} && window.lfdTeach.settled()"
    )


def pad(
    page: Any, axes: dict[int, float] | None = None, buttons: dict[int, int] | None = None
) -> float:
    """Set the scripted pad's axes and buttons; the page time of the change [ms]."""
    return page.evaluate("a => window.__pad.set(a)", {"axes": axes or {}, "buttons": buttons or {}})


def passes(page: Any, n: int = 2) -> None:
    """Wait until the page's teaching loop has read the devices at least once since now
    and ``n - 1`` send intervals later (a busy machine delays its passes: a press held for
    a fixed time could go unseen)."""
    since = page.evaluate("performance.now()")
    page.wait_for_function(
        "([since, n]) => window.lfdTeach.last >= since + (n - 1) * 20",  # SEND_MS apart
        arg=[since, n],
        polling=10,
    )


def tap(page: Any, press: Callable[[], Any], release: Callable[[], Any]) -> None:
    """Press, hold until the page's loop has read it (and two send intervals more), let
    go, wait until it has read that too."""
    press()
    passes(page, 3)
    release()
    passes(page, 3)


def push(page: Any, on: Callable[[], float], off: Callable[[], float], seconds: float) -> float:
    """Hold a deflection for ``seconds``; the page's duration between the two [s]."""
    t_on = on()
    time.sleep(seconds)  # the thing measured: a deflection held this long
    t_off = off()
    passes(page, 7)  # the last moves land
    page.wait_for_function("window.lfdTeach.settled()")
    return (t_off - t_on) / 1e3


def check_scaled_move(
    page: Any,
    studio: Studio,
    on: Callable[[], float],
    off: Callable[[], float],
    axis: int,
    sign: float,
    scale: float,
    speed: float = SPEED,
) -> None:
    """Held, a full deflection along ``axis`` for 0.5 s moves the handle by speed x time
    and the TCP target by ``scale`` times that (the other axes stay)."""
    h0, t0 = np.array(teacher(page, "t.handle")), target(studio)
    held_s = push(page, on, off, 0.5)
    h1, t1 = np.array(teacher(page, "t.handle")), target(studio)
    dh, dt = h1 - h0, t1 - t0
    expected = sign * speed * held_s
    assert abs(dh[axis] - expected) <= speed * 3 * SEND_S + 2e-4, (dh, expected)
    assert np.allclose(dt, scale * dh, atol=2e-4), (dt, scale * dh)
    others = [i for i in range(3) if i != axis]
    assert np.all(np.abs(dh[others]) < 1e-9), dh


def insert_and_record(
    page: Any,
    studio: Studio,
    record: Callable[[], None],
    down: Callable[[], Any],
    stop: Callable[[], Any],
    press_s: float = 0.0,
) -> dict[str, Any]:
    """Start recording (the device's button), push down until the latch clicks, keep
    pressing the seated plug into the jack ``press_s`` longer, stop the push, stop
    recording: the saved demonstration."""
    record()
    studio.wait(lambda: live(studio)["recording"], lambda r: r is not None, timeout=10, period=0.05)
    down()
    try:
        studio.wait(lambda: live(studio), lambda s: s["latch"], timeout=20, period=0.05)
        time.sleep(press_s)  # held on purpose: the press into the seated jack
    finally:
        stop()
    passes(page, 16)  # the loop sent the stop, 0.3 s of it
    page.evaluate("window.lfdTeach.lastDemo = null")
    record()
    page.wait_for_function("window.lfdTeach.lastDemo !== null", timeout=20_000)
    return teacher(page, "t.lastDemo")


def learns(studio: Studio, demo: dict[str, Any]) -> dict[str, Any]:
    """A model learned from ``demo`` and one sample demonstration (2 is the least) is ready."""
    sample = studio.http.get("/api/demos", params={"session": "sample"}).json()
    other = next(
        d["id"] for d in sample if d["name"].startswith("scripted") and d["id"] != demo["id"]
    )
    learn = {"demo_ids": [demo["id"], other], "clusters": 6, "components": 8}
    r = studio.http.post("/api/models", json=learn, params={"wait": "true"})
    assert r.status_code == 201 and r.json()["status"] == "ready", r.text
    return r.json()
