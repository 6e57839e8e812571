"""The recording service: start and stop the live recording (REST and the viser panel).

A recording is a store row in ``recording`` state from the first instant;
the simulation thread's recorder streams a chunk every 0.5 s to the store
writer (a crash keeps what was written: the next start turns it into an
``incomplete`` demonstration). Stopping queues the final demonstration
behind the last chunk and answers with its summary. A recording stops by
itself about a second before :data:`app.limits.MAX_SAMPLES` samples (kept
like any stopped recording, with a warning in the log), so a forgotten
recording cannot grow without bound. A recording stopped with fewer than 2
samples is not a demonstration: it is discarded (422 ``recording_too_short``,
its row deleted, so reading or exporting its id answers 404).
"""

from __future__ import annotations

import logging
import threading
from concurrent.futures import Future
from typing import Any

from app import limits
from app.errors import Conflict, RecordingTooShort, StudioError
from app.schemas import RecordingStartIn
from app.services.core import Core
from sim.errors import RecorderError
from sim.teaching.demonstration import Demonstration

log = logging.getLogger("lfd_studio.recordings")


class RecordingService:
    """Starts and stops the live recording (one at a time)."""

    def __init__(self, studio: Core) -> None:
        self._studio = studio
        #: Chunks of the current recording the store refused (full, read-only...) and
        #: the last reason: shown by GET /api/recordings, so it is not a silent loss.
        self.unsaved_chunks = 0
        self.store_error: str | None = None

    def _chunk_written(self, fut: Future[Any]) -> None:
        exc = fut.exception()
        if exc is not None:
            self.unsaved_chunks += 1
            self.store_error = str(exc)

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
            samples = [0]
            # Stop when the next second of samples could pass the limit (chunks: 0.5 s).
            at_most = max(2, limits.MAX_SAMPLES - int(body.rate_hz))

            self.unsaved_chunks, self.store_error = 0, None

            def on_chunk(arrays: dict[str, Any]) -> None:
                writer.submit(demos.append_chunk, demo_id, arrays).add_done_callback(
                    self._chunk_written
                )
                before = samples[0]
                samples[0] += len(arrays["t"])
                if before < at_most <= samples[0]:  # once (in the simulation thread)
                    threading.Thread(
                        target=self._stop_at_limit,
                        args=(demo_id, samples[0]),
                        name="lfd-recording-limit",
                        daemon=True,
                    ).start()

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

    def _stop_at_limit(self, demo_id: int, samples: int) -> None:
        if self._studio.sim.recording_id != demo_id:
            return
        log.warning(
            "recording %d reached %d samples (at most %d per demonstration): stopping it",
            demo_id,
            samples,
            limits.MAX_SAMPLES,
        )
        try:
            self.stop(demo_id)
        except (StudioError, RecorderError) as exc:  # stopped meanwhile by the user, or too short
            log.info("recording %d: the automatic stop found %s", demo_id, exc)

    def stop(self, only: int | None = None) -> dict[str, Any]:
        st = self._studio
        demos = st.store.demonstrations
        with st.control:
            demo_id = st.sim.recording_id
            if demo_id is None or (only is not None and demo_id != only):
                raise Conflict("nothing is being recorded; POST /api/recordings/start first")
            try:
                demo_id, demo = st.sim.stop_recording()
            except RecorderError as exc:
                # Fewer than 2 samples: not a demonstration, so nothing is kept (the row in
                # `recording` state is deleted; GET /api/demos/{id} answers 404 afterwards).
                st.writer.call(demos.delete, demo_id)
                raise RecordingTooShort(
                    f"{exc}; demonstration {demo_id} was discarded (nothing is kept of a "
                    "recording this short): record again, longer"
                ) from exc
            st.writer.call(demos.finish_recording, demo_id, demo)
            return demos.info(demo_id)
