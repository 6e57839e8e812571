"""The studio server: one FastAPI app whose lifespan owns the live simulation and viser.

:func:`create_app` builds the app; its lifespan, on start-up, opens the store
(unless given one), starts the store writer, the job lanes, the viser server
with the cell's scene and the simulation thread, and, on a store without any
demonstration, synthesises the "sample" session's six scripted
demonstrations in the background (``/api/health`` answers meanwhile and
reports their progress). On shutdown it stops them in reverse order: jobs,
the simulation thread (an executing run ends ``stopped``, an open recording
is kept), the writer (every queued write lands), viser, the store.
"""

from __future__ import annotations

import hmac
import logging
import os
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from pathlib import Path

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app import limits
from app.api import ROUTERS
from app.api.context import SampleStatus, Studio
from app.errors import error_json, install_error_handler
from app.jobs import Job
from app.store import SAMPLE_SESSION, Store

log = logging.getLogger("lfd_studio")

__all__ = ["SAMPLE_ENV", "TOKEN_ENV", "Settings", "create_app"]

#: Set to "0" to skip the sample session on first start (tests, benchmarks).
SAMPLE_ENV = "LFD_STUDIO_SAMPLE"
TOKEN_ENV = "LFD_STUDIO_TOKEN"
#: The paths whose bodies may reach app.limits.MAX_UPLOAD (others: MAX_BODY).
_UPLOAD_PATHS = ("/api/demos",)
_LOOPBACK = ("127.0.0.1", "localhost", "::1")
#: The studio page's files, served under /static (the page itself at /).
_STATIC = Path(__file__).resolve().parents[1] / "static"


@dataclass(frozen=True, kw_only=True)
class Settings:
    """How the studio runs.

    Attributes:
        data_dir: the store's folder.
        host: the interface both servers bind; port / viser_port: their ports (0: any).
        lite: light 3-D rendering (no shadows, no environment map).
        token: bearer token every mutating request must carry (required off loopback).
        sample: synthesise the sample session on a store without demonstrations.
        viser: start the 3-D view (off only for tooling without a network).
    """

    data_dir: Path
    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 8080
    lite: bool = False
    token: str | None = None
    sample: bool = field(default_factory=lambda: os.environ.get(SAMPLE_ENV, "1") != "0")
    viser: bool = True

    @property
    def loopback(self) -> bool:
        return self.host in _LOOPBACK


def _first_start(store: Store) -> bool:
    """An empty store, or one whose only content is an unfinished sample session."""
    if store.counts()["demonstrations"] > 0:
        return False
    names = [s["name"] for s in store.sessions.list()]
    return names in ([], [SAMPLE_SESSION])


def _start_sample(st: Studio) -> None:
    from app.api.demos import synthesize_into

    session_id = st.store.sessions.ensure(SAMPLE_SESSION)
    st.sample.status = "pending"

    def work(job: Job) -> object:
        st.sample.status = "running"

        def report(fraction: float, stage: str) -> None:
            job.report(fraction, stage)
            st.sample.progress = fraction

        try:
            result = synthesize_into(
                st, session_id, 6, 0, 100.0, report=report, stop=job.stop_event
            )
        except BaseException as exc:
            st.sample.status, st.sample.error = "failed", f"{type(exc).__name__}: {exc}"
            raise
        st.sample.demos = len(result["demo_ids"])
        st.sample.status = "done" if st.sample.demos == 6 else "failed"
        return result

    st.jobs.submit("synth", work, ref={"session_id": session_id, "sample": True})


def _build(settings: Settings, store: Store) -> Studio:
    from app.api.recordings import RecordingService
    from app.api.runs import RunService
    from app.jobs import Jobs, StoreWriter
    from app.simthread import SimThread
    from sim import Cell

    cell = Cell()
    scene = None
    viser_url = None
    viser_server = None
    if settings.viser:
        from app.scene import StudioScene, start_viser

        viser_server = start_viser(settings.host, settings.viser_port)
        scene = StudioScene(viser_server, cell.model, focus=cell.mouth_home, lite=settings.lite)
        viser_url = f"http://{_display_host(settings.host)}:{viser_server.get_port()}/"
    st = Studio(
        settings=settings,
        store=store,
        sim=SimThread(cell, scene),
        writer=StoreWriter(),
        jobs=Jobs(),
        recordings=None,  # type: ignore[arg-type]
        runs=None,  # type: ignore[arg-type]
        scene=scene,
        viser_url=viser_url,
        sample=SampleStatus(),
    )
    st.recordings = RecordingService(st)
    st.runs = RunService(st)
    st.viser_server = viser_server
    return st


def _display_host(host: str) -> str:
    return "127.0.0.1" if host in ("0.0.0.0", "") else host  # noqa: S104


def _stop(st: Studio) -> None:
    st.jobs.shutdown(timeout=20.0)
    st.sim.stop()
    st.writer.close()
    if st.scene is not None:
        st.scene.stop()
    if st.viser_server is not None:
        st.viser_server.stop()
    st.store.close()


def create_app(settings: Settings, *, store: Store | None = None) -> FastAPI:
    """The studio app. ``store``: an open store the app takes over (closed at shutdown);
    None opens ``settings.data_dir`` at start-up."""

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        opened = store if store is not None else Store.open(settings.data_dir)
        try:
            st = _build(settings, opened)
        except BaseException:
            opened.close()
            raise
        st.api_url = f"http://{_display_host(settings.host)}:{app.state.port or settings.port}/"
        st.sim.start()
        first = _first_start(opened)
        opened.sessions.ensure(SAMPLE_SESSION)  # the default session of every request
        if settings.sample and first:
            _start_sample(st)
        gui = None  # the panel, gizmo and overlays inside the 3-D view (app.gui)
        if st.viser_server is not None:
            from app.gui import StudioGui

            gui = StudioGui(st)
        app.state.studio = st
        on_ready = getattr(app.state, "on_ready", None)
        if on_ready is not None:
            on_ready(st)
        try:
            yield
        finally:
            app.state.studio = None
            if gui is not None:
                gui.stop()
            _stop(st)

    app = FastAPI(
        title="LfD Studio",
        version="0.1.0",
        summary="Teach, learn and execute an RJ45 insertion by demonstration.",
        description=(
            "REST API of the studio. Units: positions in metres, forces in newtons, times in "
            "seconds, except fields suffixed `_mm` or `_hz`. Errors are JSON "
            '`{"error": code, "detail": what was wrong and what is allowed}`.'
        ),
        lifespan=lifespan,
    )
    app.state.port = None
    app.state.studio = None
    install_error_handler(app)
    for router in ROUTERS:
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=_STATIC), name="static")
    app.add_middleware(_Guard, token=settings.token)
    return app


class _Guard:
    """Pure ASGI middleware: with a token, bearer auth on changes (401, checked first, so
    a request without the token learns nothing else), then the body size limits (413:
    a declared ``Content-Length`` at once, a chunked body while it arrives). No CORS
    headers are ever added: browsers keep other origins' pages out. (Pure ASGI, not
    ``@app.middleware``: it adds microseconds, not a task per request, to the 50 Hz
    state polls.)"""

    def __init__(self, app: ASGIApp, token: str | None) -> None:
        self.app = app
        self.token = None if token is None else f"Bearer {token}".encode()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        from app.errors import PayloadTooLarge, Unauthorized

        headers = dict(scope.get("headers") or ())
        changes = scope.get("method") not in ("GET", "HEAD", "OPTIONS")
        if self.token is not None and changes:
            if not hmac.compare_digest(headers.get(b"authorization", b""), self.token):
                exc: Exception = Unauthorized(
                    "this studio needs its token on every change: send the header "
                    "'Authorization: Bearer <token>' (see --token / LFD_STUDIO_TOKEN)"
                )
                await error_json(exc)(scope, receive, send)
                return
        upload = scope.get("path") in _UPLOAD_PATHS
        limit = limits.MAX_UPLOAD if upload else limits.MAX_BODY
        declared = headers.get(b"content-length", b"")
        if declared.isdigit() and int(declared) > limit:
            exc = PayloadTooLarge(
                f"the body has {int(declared)} bytes; at most {limit} are accepted here"
            )
            await error_json(exc)(scope, receive, send)
            return
        if changes and not upload and not declared and b"transfer-encoding" in headers:
            body = await _read_body(receive, limit)
            if body is None:
                exc = PayloadTooLarge(f"the body is larger than {limit} bytes, the most accepted")
                await error_json(exc)(scope, receive, send)
                return
            receive = _replay(body, receive)
        await self.app(scope, receive, send)


async def _read_body(receive: Receive, limit: int) -> bytes | None:
    """A chunked request body, or None as soon as it passes ``limit`` bytes."""
    chunks, size = [], 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return b"".join(chunks)
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


def _replay(body: bytes, receive: Receive) -> Receive:
    """A ``receive`` that hands the app ``body`` at once, then defers to ``receive``."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replay
