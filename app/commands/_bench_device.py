"""The device figure of ``bench teach``: device input to TCP target, in a real browser.

Starts ``lfd-studio serve --lite`` on free ports (temporary store, no sample session)
and opens the studio page in headless Chromium with the scripted gamepad and SpaceMouse
(:mod:`app.commands._scripted_devices`) and Playwright's keyboard; the page's 3-D view
is left empty (its software WebGL would take the CPU this measures). Each device in
turn engages and then changes its input at seeded random moments (every 40-140 ms) for
``seconds``, through the page's own teaching loop (``static/js/teach.js``), which times
every input from the device's own timestamp (the Gamepad's ``timestamp``, the HID
report's or the key event's) to the reply of the first handle move that carries it.
The server answers a move once its target is in force between two simulation ticks,
so that time bounds the input-to-target time from above.

The page sends the held handle every send interval (20 ms) and an input at once (a
SpaceMouse report, a key, a change of the gamepad's timestamp, which it watches every
4 ms), one request in flight; the goal allows an input the send interval and two
simulation ticks (:data:`~app.live.CHUNK_STEPS` physics steps, 10 ms) on top, and the
figure is what it took beyond the send interval, in those ticks.

After a warm-up round, each device runs ``rounds`` rounds; its figures are from the
least disturbed round (the lowest p95: other processes on a shared machine only ever
add to a round trip), and ``device_<kind>_beyond_send_ticks_rounds`` lists every
round's p95.

Figures (flat keys, ``device_`` then the device):
    device_<kind>_input_to_target_ms / _p95 / _max: median, p95 and largest time from a
        device input to its target in force [ms].
    device_<kind>_beyond_send_ticks / _max: the p95 and the largest of that time less the
        page's send interval, in simulation ticks (goal <= 2).
    device_<kind>_server_ticks_max: ticks from a move's arrival at the simulation thread
        to its target in force (the server's own share).
    device_<kind>_updates_per_s: handle moves a second while engaged (goal >= 30).
    device_beyond_send_ticks: the largest p95 over the devices (the headline figure);
        device_send_ms: the page's send interval; device_<kind>_inputs: inputs timed;
        device_load_1m: the machine's load average when the part began.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from app.commands._scripted_devices import SCRIPTED_DEVICES
from app.live import CHUNK_STEPS
from sim import CellConfig

__all__ = ["DEVICES", "GOAL_BEYOND_TICKS", "GOAL_UPDATES_HZ", "measure"]

#: Goals from the issue: ticks beyond the send interval, and updates a second.
GOAL_BEYOND_TICKS = 2.0
GOAL_UPDATES_HZ = 30.0
#: The devices measured, in order.
DEVICES = ("gamepad", "spacemouse", "keyboard")
#: Debian's Chromium (Playwright cannot download its own browser here).
CHROMIUM = "/usr/bin/chromium"
_CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--no-first-run", "--use-gl=swiftshader"]
#: Full deflection of the scripted SpaceMouse [raw counts].
_HID_FULL = 350
#: The gamepad's left-stick x, its RB, and the keys that move along x.
_LEFT_X, _RB = 0, 5
_KEYS = ("KeyD", "KeyA")


def _chromium() -> str | None:
    if Path(CHROMIUM).exists():
        return CHROMIUM
    return shutil.which("chromium") or shutil.which("chromium-browser")


_Inputs = tuple[Callable[[], None], Callable[[int], None], Callable[[], None]]


def _inputs(page: Any, kind: str) -> _Inputs:
    """(engage, set input ``i`` (a new deflection each call), let go) of ``kind``."""
    pad = "window.__pad.set"
    if kind == "gamepad":
        return (
            lambda: page.evaluate(f"{pad}({{buttons: {{{_RB}: 1}}}})"),
            lambda i: page.evaluate(f"{pad}({{axes: {{{_LEFT_X}: {0.6 if i % 2 else -0.6}}}}})"),
            lambda: page.evaluate(f"{pad}({{axes: {{{_LEFT_X}: 0}}, buttons: {{{_RB}: 0}}}})"),
        )
    if kind == "spacemouse":

        def toggle() -> None:
            page.evaluate("window.__hid.buttons(1)")
            page.evaluate("window.__hid.buttons(0)")

        def let_go() -> None:
            page.evaluate("window.__hid.translate(0, 0, 0)")
            toggle()

        full = _HID_FULL * 6 // 10
        return (
            toggle,
            lambda i: page.evaluate(f"window.__hid.translate({full if i % 2 else -full}, 0, 0)"),
            let_go,
        )
    kb = page.keyboard

    def key(i: int) -> None:
        kb.up(_KEYS[(i + 1) % 2])
        kb.down(_KEYS[i % 2])

    def up() -> None:
        for k in _KEYS:
            kb.up(k)

    return lambda: kb.down(_KEYS[0]), key, up


def _drive(page: Any, kind: str, seconds: float, rng: np.random.Generator) -> dict[str, Any]:
    """Engage ``kind``, change its input at random moments for ``seconds``, let go; the
    page's raw latencies."""
    engage, set_input, let_go = _inputs(page, kind)
    page.evaluate(
        "(() => { const t = window.lfdTeach; t.handle = [0, 0, 0]; t.moves = 0;"
        " t.latency = { readToReply: [], inputToTarget: [], ticks: [] }; })()"
    )
    engage()
    page.wait_for_function("window.lfdTeach.held && window.lfdTeach.settled()")
    t0 = time.perf_counter()
    i = 0
    while time.perf_counter() - t0 < seconds:
        set_input(i)
        i += 1
        time.sleep(float(rng.uniform(0.04, 0.14)))
    held_s = time.perf_counter() - t0
    let_go()
    page.wait_for_function("!window.lfdTeach.held && window.lfdTeach.settled()")
    got = page.evaluate(
        "(() => { const t = window.lfdTeach;"
        " return { lat: t.latency, moves: t.moves, send_ms: t.stats().send_ms }; })()"
    )
    return {**got, "held_s": held_s}


def _figures(kind: str, got: dict[str, Any], tick_ms: float) -> dict[str, Any]:
    ms = np.array(got["lat"]["inputToTarget"], dtype=float)
    server = np.array(got["lat"]["ticks"], dtype=float)
    trip = np.array(got["lat"]["readToReply"], dtype=float)
    beyond = (ms - float(got["send_ms"])) / tick_ms
    k = f"device_{kind}"
    return {
        f"{k}_input_to_target_ms": round(float(np.median(ms)), 2),
        f"{k}_input_to_target_ms_p95": round(float(np.percentile(ms, 95)), 2),
        f"{k}_input_to_target_ms_max": round(float(ms.max()), 2),
        f"{k}_beyond_send_ticks": round(float(np.percentile(beyond, 95)), 2),
        f"{k}_beyond_send_ticks_max": round(float(beyond.max()), 2),
        f"{k}_round_trip_ms": round(float(np.median(trip)), 2),
        f"{k}_round_trip_ms_p95": round(float(np.percentile(trip, 95)), 2),
        f"{k}_server_ticks_max": int(server.max()) if server.size else None,
        f"{k}_updates_per_s": round(got["moves"] / got["held_s"], 1),
        f"{k}_inputs": int(ms.size),
    }


def _wait_healthy(http: Any, timeout: float = 60.0) -> None:
    import httpx

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if http.get("/api/health").status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    raise RuntimeError("the server did not answer /api/health")


def _page(browser: Any, url: str, viser_port: int) -> Any:
    page = browser.new_context(viewport={"width": 1200, "height": 800}).new_page()
    page.add_init_script(SCRIPTED_DEVICES)
    page.route(f"http://127.0.0.1:{viser_port}/**", lambda route: route.abort())
    page.goto(url + "/", wait_until="domcontentloaded")
    page.wait_for_selector("body[data-ready='1']", timeout=60_000)
    page.evaluate("window.__pad.connect()")
    page.click("#hid-connect")  # WebHID needs the user's gesture
    page.wait_for_selector("#teach-devices [data-kind='spacemouse'][data-connected='1']")
    page.locator("body").click(position={"x": 5, "y": 5})  # the keyboard's focus
    return page


def _best(kind: str, rounds: list[dict[str, Any]]) -> dict[str, Any]:
    """The least disturbed round's figures, with every round's p95."""
    key = f"device_{kind}_beyond_send_ticks"
    best = min(rounds, key=lambda r: r[key])
    return {**best, f"{key}_rounds": [r[key] for r in rounds]}


def measure(seconds: float = 3.0, rounds: int = 5, seed: int = 0) -> dict[str, Any]:
    """The device figures (see the module's docstring), or ``device_skipped`` saying why
    there are none (no Playwright, no Chromium)."""
    chromium = _chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return {"device_skipped": "playwright is not installed (pip install -e '.[test]')"}
    if chromium is None:
        return {"device_skipped": f"no Chromium ({CHROMIUM}): bash scripts/ensure-chromium.sh"}
    import httpx

    from app.commands.bench_serve import _start_server

    tick_ms = CHUNK_STEPS * CellConfig().timestep * 1e3
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"device_load_1m": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory(prefix="lfd-bench-device-") as tmp:
        proc, url, viser_port = _start_server(
            Path(tmp) / "data", Path(tmp) / "server.log", args=("--lite",)
        )
        try:
            with httpx.Client(base_url=url, timeout=30.0) as http, sync_playwright() as p:
                _wait_healthy(http)
                http.put("/api/teach/scale", json={"scale": 1.0})
                browser = p.chromium.launch(
                    executable_path=chromium, headless=True, args=_CHROMIUM_ARGS
                )
                page = _page(browser, url, viser_port)
                send_ms = page.evaluate("window.lfdTeach.stats().send_ms")
                _drive(page, DEVICES[0], 1.0, rng)  # warm-up (compiled code, connections)
                for kind in DEVICES:
                    got = []
                    for _ in range(rounds):
                        http.post("/api/teach/reset")
                        time.sleep(0.5)
                        got.append(_figures(kind, _drive(page, kind, seconds, rng), tick_ms))
                    out.update(_best(kind, got))
                browser.close()
        finally:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
    worst = max(out[f"device_{k}_beyond_send_ticks"] for k in DEVICES)
    rate = min(out[f"device_{k}_updates_per_s"] for k in DEVICES)
    return {
        **out,
        "device_beyond_send_ticks": worst,
        "device_beyond_send_goal_ticks": GOAL_BEYOND_TICKS,
        "device_send_ms": send_ms,
        "device_tick_ms": tick_ms,
        "device_goals_met": bool(worst <= GOAL_BEYOND_TICKS and rate >= GOAL_UPDATES_HZ),
    }
