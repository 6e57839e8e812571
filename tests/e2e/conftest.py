"""Browser end-to-end fixtures: a real ``lfd-studio serve --lite`` and Debian's Chromium.

* ``studio``: one server process for this folder's tests, per worker (session scope: a
  worker that runs browser modules between others keeps it instead of starting a new
  one, about 6 s each time; idle it sleeps at about 0.03 cores), on free ports, with a
  temporary store and the first-start sample session (six scripted
  demonstrations) switched on; ``studio.url``, ``studio.viser_url``,
  ``studio.http`` (an httpx client), ``studio.log()``.
* ``browser``: Chromium driven by Playwright through ``executable_path``
  (``playwright install`` cannot download here); headless, ``--no-sandbox``,
  software WebGL.
* ``new_page``: factory for a fresh context + page (each its own "browser user").
* ``artifacts``: folder for screenshots (paths are printed so the run log lists them).
* ``home``: the live cell at home with scale 1 before and after a test.
* ``without_viewer(page, studio)``: the page's embedded 3-D view left empty.

The tests here are skipped, not failed, only when Chromium itself is missing
(the README's test command installs it).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from tests.app.conftest import ServerProcess
from tests.support import wait_for

CHROMIUM = "/usr/bin/chromium"
_HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test in this folder is a ``browser`` test (``-m "not browser"`` skips them)."""
    for item in items:
        if _HERE in Path(str(item.path)).parents:
            item.add_marker(pytest.mark.browser)


CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
]


class Studio(ServerProcess):
    """A running ``lfd-studio serve --lite`` subprocess with the sample session on."""

    def __init__(self, data_dir: Path, log_path: Path) -> None:
        super().__init__(data_dir, log_path, sample=True, args=("--lite",))

    def start(self, timeout: float = 120.0) -> Studio:
        super().start(timeout)
        if not self.viser_url:
            raise RuntimeError(f"the studio did not print its 3D view URL:\n{self.log()}")
        self.wait(
            lambda: self.http.get("/api/health").json(),
            lambda h: h.get("sample", {}).get("status") in ("done", "skipped", "failed"),
            timeout=timeout,
        )
        return self

    def wait(
        self,
        fn: Callable[[], Any],
        pred: Callable[[Any], bool],
        timeout: float = 60.0,
        period: float = 0.2,
    ) -> Any:
        """Poll ``fn()`` until ``pred(value)`` (transport errors retried); the value."""
        return wait_for(fn, pred, timeout, period, retry=httpx.TransportError)


@pytest.fixture(scope="session")
def studio(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Studio]:
    root = tmp_path_factory.mktemp("studio")
    s = Studio(root / "data", root / "server.log").start()
    print(f"\n[e2e] studio {s.url}  3D view {s.viser_url}  log {s.log_path}")
    yield s
    s.terminate()


@pytest.fixture(scope="package")
def browser() -> Iterator[Any]:
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} missing: run the README's test command, which installs it")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


#: Frames a second the 3-D view may draw in these tests. viser's client draws
#: back to back while anything in the scene moves (and for 250 ms after each change),
#: and one frame of the cell costs software WebGL 0.1-0.3 s of CPU: uncapped, a page
#: with a moving arm took 1.2-1.5 of the machine's two cores, 0.76 at 3 frames a
#: second. The tests read the view in screenshots and through its panel; a few frames
#: a second show every state they wait for.
VIEW_FPS = 3
#: The client's idle frame (its render heartbeat, a safety net for changes that ask
#: for no frame) comes every this many seconds here, not every second: at rest a page
#: cost 0.22-0.35 cores, nearly all of it that frame, and 0.13 with it every 3 s.
#: (viser's websocket retry shares the one-second interval: a reconnect here waits up
#: to this long.)
VIEW_HEARTBEAT_S = 3.0


def _frame_cap(viser_url: str, fps: float, heartbeat_s: float) -> str:
    """An init script for the viser client's frames (the studio page's own are left
    alone): ``requestAnimationFrame`` callbacks run together, at most ``fps`` times a
    second, and its one-second intervals run every ``heartbeat_s``."""
    port = viser_url.rstrip("/").rsplit(":", 1)[1]
    return f"""
if (location.port === "{port}") {{
  const every = window.setInterval.bind(window);
  window.setInterval = (fn, ms, ...args) =>
    every(fn, ms === 1000 ? {heartbeat_s * 1000:.0f} : ms, ...args);
  const raf = window.requestAnimationFrame.bind(window);
  const gap = 1000 / {fps};
  const queued = new Map();
  let ids = 0, timer = null, last = -Infinity;
  window.__frames = 0;  // frames drawn: drawn() waits on it
  const flush = (t) => {{
    timer = null;
    window.__frames += 1;
    last = performance.now();
    const callbacks = [...queued.values()];
    queued.clear();
    for (const cb of callbacks) {{
      try {{ cb(t); }} catch (e) {{ queueMicrotask(() => {{ throw e; }}); }}
    }}
  }};
  window.requestAnimationFrame = (cb) => {{
    const id = ++ids;
    queued.set(id, cb);
    if (timer === null) {{
      timer = setTimeout(() => raf(flush), Math.max(0, last + gap - performance.now()));
    }}
    return id;
  }};
  window.cancelAnimationFrame = (id) => {{ queued.delete(id); }};
}}"""


def drawn(page: Any, frames: int = 2, timeout_s: float = 15.0) -> None:
    """Wait until the 3-D view (a page on the viser port, with the frame cap) has drawn
    ``frames`` frames since now: a change made before the call is on the screen."""
    since = page.evaluate("window.__frames")
    page.wait_for_function(
        "([since, n]) => window.__frames >= since + n",
        arg=[since, frames],
        timeout=timeout_s * 1e3,
    )


@pytest.fixture
def new_page(browser: Any, studio: Studio) -> Iterator[Callable[..., Any]]:
    contexts: list[Any] = []
    cap = _frame_cap(studio.viser_url, VIEW_FPS, VIEW_HEARTBEAT_S)

    def make(width: int = 1400, height: int = 900) -> Any:
        ctx = browser.new_context(viewport={"width": width, "height": height})
        ctx.add_init_script(cap)
        ctx.set_default_timeout(60_000)
        contexts.append(ctx)
        return ctx.new_page()

    yield make
    for ctx in contexts:
        ctx.close()


@pytest.fixture(scope="package")
def artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("e2e-artifacts")
    print(f"\n[e2e] screenshots under {path}")
    return path


@pytest.fixture
def home(studio: Studio) -> Iterator[dict[str, Any]]:
    """The cell at home with scale 1 before and after a test (after any run or recording
    another test left going)."""
    studio.wait(
        lambda: studio.http.get("/api/state").json(),
        lambda s: s["mode"] != "running" and s["recording"] is None,
        timeout=90,
    )
    studio.http.put("/api/teach/scale", json={"scale": 1.0})
    studio.http.post("/api/teach/reset")
    yield studio.wait(
        lambda: studio.http.get("/api/state").json(),
        lambda s: float(np.linalg.norm(s["tcp_velocity"][:3])) < 1e-3,
        timeout=20,
    )
    studio.http.post("/api/teach/release")
    studio.http.put("/api/teach/scale", json={"scale": 1.0})
    studio.http.post("/api/teach/reset")


def without_viewer(page: Any, studio: Studio) -> None:
    """Refuse the page's requests to the viser server: the embedded 3-D view stays empty,
    so that its software WebGL (most of a core, continuously) leaves the CPU to the studio
    and to the tests beside this one. For tests that check the page, not the view."""
    page.route(studio.viser_url.rstrip("/") + "/**", lambda route: route.abort())


def open_studio_page(new_page: Any, studio: Studio) -> tuple[Any, list[str]]:
    """A new tab on the studio page without its 3-D view (:func:`without_viewer`), ready,
    and the list its page errors are collected into."""
    page = new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    without_viewer(page, studio)
    page.goto(studio.url + "/", wait_until="domcontentloaded")
    page.wait_for_selector("body[data-ready='1']")
    return page, errors


def shot(page: Any, folder: Path, name: str) -> Path:
    """Save a full-page screenshot as a test artefact and print its path."""
    path = folder / f"{name}.png"
    page.screenshot(path=str(path))
    print(f"[e2e] screenshot {path}")
    return path
