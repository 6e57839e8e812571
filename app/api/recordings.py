"""Recording through REST: ``POST /api/recordings/start`` and ``/stop``.

The work is :class:`app.services.recordings.RecordingService`'s (shared with
the viser panel); these routes parse and shape.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, status

from app.api.deps import SeatDep, StudioDep
from app.schemas import DemoOut, RecordingStartIn

router = APIRouter(prefix="/api/recordings", tags=["recordings"])


@router.post(
    "/start",
    status_code=status.HTTP_201_CREATED,
    response_model=DemoOut,
    summary="Start recording a demonstration from the live cell",
)
def start_recording(
    st: StudioDep, seat: SeatDep = None, body: RecordingStartIn | None = None
) -> dict[str, Any]:
    """Begins a demonstration in ``session`` at ``rate_hz``; move the handle with
    ``/api/teach/*`` while it records. Every field has a default: no body is ``{}``.
    409 while recording or while a run executes, or when the request's seat does not
    hold control."""
    st.lease.require(seat, "recording")
    return st.recordings.start(body or RecordingStartIn.model_validate({}))


@router.post("/stop", response_model=DemoOut, summary="Stop recording; returns the demonstration")
def stop_recording(st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """Ends the recording. The demonstration is ``complete`` when the plug ended
    latched, else ``incomplete`` (kept either way). 409 when nothing is recorded.
    422 ``recording_too_short`` when it has fewer than 2 samples (stopped within one
    sample period of its start): that is no demonstration, so it is discarded, and
    ``GET /api/demos/{id}`` and ``GET /api/demos/{id}/data`` answer 404 for its id."""
    return st.recordings.stop()


@router.get("", summary="The recording in progress, if any")
def current_recording(st: StudioDep) -> dict[str, Any]:
    """``{recording, demo_id, samples, rate_hz, duration_s}``; with ``unsaved_chunks`` and
    ``store_error`` when the store refused some of its chunks (full, read-only)."""
    rec = st.sim.snapshot().recording
    out: dict[str, Any] = {"recording": rec is not None, **(rec or {})}
    if rec is not None and st.recordings.unsaved_chunks:
        # Still recorded in memory (kept at stop if the store takes it then), but not
        # crash-safe: the store refused these chunks.
        out["unsaved_chunks"] = st.recordings.unsaved_chunks
        out["store_error"] = st.recordings.store_error
    return out
