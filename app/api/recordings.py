"""Recording through REST: ``POST /api/recordings/start`` and ``/stop``.

A recording is a store row in ``recording`` state from the first instant;
the simulation thread's recorder streams a chunk every 0.5 s to the store
writer (a crash keeps what was written: the next start turns it into an
``incomplete`` demonstration). Stopping queues the final demonstration
behind the last chunk and answers with its summary.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from fastapi import APIRouter, status

from app.api.context import StudioDep
from app.errors import Conflict
from app.schemas import DemoOut, RecordingStartIn
from sim.demonstration import Demonstration
from sim.errors import RecorderError

if TYPE_CHECKING:
    from app.api.context import Studio

log = logging.getLogger("lfd_studio.api")
router = APIRouter(prefix="/api/recordings", tags=["recordings"])


class RecordingService:
    """Starts and stops the live recording (one at a time)."""

    def __init__(self, studio: Studio) -> None:
        self._studio = studio

    def start(self, body: RecordingStartIn) -> dict[str, Any]:
        st = self._studio
        with st.control:
            session_id = st.session_id(body.session)
            st.sim.check_idle("recording")
            scale = st.sim.snapshot().scale
            demos = st.store.demonstrations
            demo_id = demos.begin_recording(
                session_id,
                {"rate": body.rate_hz, "source": body.source, "scale": scale},
                name=body.name,
            )
            writer = st.writer

            def on_chunk(arrays: dict[str, Any]) -> None:
                writer.submit(demos.append_chunk, demo_id, arrays)

            def on_shutdown(demo: Demonstration | None) -> None:
                if demo is None:
                    writer.submit(demos.delete, demo_id)
                else:
                    writer.submit(demos.finish_recording, demo_id, demo)

            try:
                st.sim.start_recording(
                    demo_id,
                    rate=body.rate_hz,
                    source=body.source,
                    on_chunk=on_chunk,
                    on_shutdown=on_shutdown,
                )
            except BaseException:
                demos.delete(demo_id)
                raise
            return demos.info(demo_id)

    def stop(self) -> dict[str, Any]:
        st = self._studio
        demos = st.store.demonstrations
        with st.control:
            demo_id = st.sim.recording_id
            if demo_id is None:
                raise Conflict("nothing is being recorded; POST /api/recordings/start first")
            try:
                demo_id, demo = st.sim.stop_recording()
            except RecorderError:
                st.writer.call(demos.delete, demo_id)  # fewer than 2 samples: nothing to keep
                raise
            st.writer.call(demos.finish_recording, demo_id, demo)
            return demos.info(demo_id)


@router.post(
    "/start",
    status_code=status.HTTP_201_CREATED,
    response_model=DemoOut,
    summary="Start recording a demonstration from the live cell",
)
def start_recording(body: RecordingStartIn, st: StudioDep) -> dict[str, Any]:
    """Begins a demonstration in ``session`` at ``rate_hz``; move the handle with
    ``/api/teach/*`` while it records. 409 while recording or while a run executes."""
    return st.recordings.start(body)


@router.post("/stop", response_model=DemoOut, summary="Stop recording; returns the demonstration")
def stop_recording(st: StudioDep) -> dict[str, Any]:
    """Ends the recording. The demonstration is ``complete`` when the plug ended
    latched, else ``incomplete`` (kept either way). 409 when nothing is recorded."""
    return st.recordings.stop()


@router.get("", summary="The recording in progress, if any")
def current_recording(st: StudioDep) -> dict[str, Any]:
    rec = st.sim.snapshot().recording
    return {"recording": rec is not None, **(rec or {})}
