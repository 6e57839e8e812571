"""The studio server: the composition root, one FastAPI app whose lifespan owns the rest.

:func:`create_app` builds the app; its lifespan, on start-up, opens the store
(unless given one), starts the store writer, the job lanes, the viser server
with the cell's scene and the simulation thread, and, on a store without any
demonstration, synthesises the "sample" session's six scripted
demonstrations in the background (``/api/health`` answers meanwhile and
reports their progress). The job lanes get a pool of worker processes
(:mod:`app.runtime.workers`, started on first use) for their heavy work, so
the simulation thread's process keeps its GIL. On shutdown it stops them in
reverse order: jobs (then their worker processes), the simulation thread
(an executing run ends ``stopped``, an open recording is kept), the writer
(every queued write lands), viser, the store.

This is the one module that knows every room of ``app``: the settings, the
store, the live cell, the services and both web front doors (``api``,
``viewer``).
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from app.api import ROUTERS
from app.api.errors import install_error_handler
from app.api.guard import Guard
from app.live import SimThread
from app.runtime.workers import WorkerPool
from app.services.jobs import Jobs, StoreWriter
from app.services.sample import first_start, start_sample
from app.services.studio import Studio
from app.settings import SAMPLE_ENV, TOKEN_ENV, Settings
from app.store import SAMPLE_SESSION, Store

log = logging.getLogger("lfd_studio")

__all__ = ["SAMPLE_ENV", "TOKEN_ENV", "Settings", "create_app"]

#: The studio page's files, served under /static (the page itself at /).
_STATIC = Path(__file__).resolve().parents[1] / "static"


def _build(settings: Settings, store: Store) -> Studio:
    from sim import Cell

    cell = Cell()
    scene = None
    viser_url = None
    viser_server = None
    if settings.viser:
        from app.viewer.scene import StudioScene, start_viser

        viser_server = start_viser(settings.host, settings.viser_port)
        scene = StudioScene(viser_server, cell.model, focus=cell.mouth_home, lite=settings.lite)
        viser_url = f"http://{settings.display_host}:{viser_server.get_port()}/"
    return Studio(
        settings=settings,
        store=store,
        sim=SimThread(cell, scene),
        writer=StoreWriter(),
        jobs=Jobs(workers=_worker_pool()),
        scene=scene,
        viser_server=viser_server,
        viser_url=viser_url,
    )


#: Niceness added to the worker processes: the live simulation thread keeps its core.
WORKER_NICE = 10


def _worker_pool() -> WorkerPool:
    """The processes that learning, headless runs, experiments and sweeps run in (one
    per core, started on first use, each building its cell once); closed at shutdown
    by ``Jobs.shutdown``."""
    return WorkerPool(nice=WORKER_NICE, warm="app.runtime.worker_tasks:warm")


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
        opened = (
            store
            if store is not None
            else Store.open(settings.data_dir, max_bytes=settings.max_store_bytes)
        )
        try:
            st = _build(settings, opened)
        except BaseException:
            opened.close()
            raise
        st.api_url = f"http://{settings.display_host}:{app.state.port or settings.port}/"
        st.sim.start()
        first = first_start(opened)
        opened.sessions.ensure(SAMPLE_SESSION)  # the default session of every request
        if settings.sample and first:
            start_sample(st)
        gui = None  # the panel, gizmo and overlays inside the 3-D view (app.viewer)
        if st.viser_server is not None:
            from app.viewer import StudioGui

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
    app.add_middleware(Guard, token=settings.token)
    return app
