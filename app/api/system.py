"""Health, the live state snapshot, diagnostics and the landing page."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import FileResponse, HTMLResponse, Response

from app.api.deps import StudioDep
from app.schemas import StateOut
from app.services import system

router = APIRouter(tags=["system"])

_STATIC = Path(__file__).resolve().parents[2] / "static"


@router.get("/api/health", summary="Is the studio up? (answers at once from the first moment)")
def health(st: StudioDep) -> dict[str, Any]:
    return system.health(st)


@router.get("/api/state", response_model=StateOut, summary="The latest live snapshot")
async def state(st: StudioDep) -> dict[str, Any]:
    """Time, TCP pose, force, fixture, depth, latch and mode, published >= 100 Hz by the
    simulation thread (this only reads the latest snapshot)."""
    return system.state_dict(st)


@router.get("/api/diagnostics", summary="Simulation loop and store figures")
def diagnostics(st: StudioDep) -> dict[str, Any]:
    """Tick cost, scene push cost per frame (``scene_push_ms``), handle-to-target ticks,
    real-time ratio, re-syncs, the store writer's errors and the store's row counts."""
    return system.diagnostics(st)


@router.get("/", include_in_schema=False)
def index(st: StudioDep) -> Response:
    page = _STATIC / "index.html"
    if page.is_file():
        return FileResponse(page)
    viser = st.viser_url or "(not running)"
    return HTMLResponse(
        "<!doctype html><title>LfD Studio</title><h1>LfD Studio</h1>"
        f'<p>3D view: <a href="{viser}">{viser}</a></p>'
        '<p>REST API: <a href="/docs">/docs</a> (OpenAPI at /openapi.json)</p>'
    )
