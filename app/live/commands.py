"""The commands the simulation thread applies between two ticks.

:class:`LiveCommands` is the caller-facing half of
:class:`~app.live.loop.SimThread`: every method wraps its work in a closure
and hands it to :meth:`call`, which queues it for the simulation thread and
waits for the reply. Only the closures touch the cell, the haptic mapping,
the recorder and the live run, so they never race the physics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from app.errors import Conflict
from app.live.fixture import fixture_info, rest_time
from app.live.snapshot import MoveResult, Timings
from sim.cell.core import Cell, CellState
from sim.cell.disturbance import Disturbance
from sim.cell.fixture import FixturePose
from sim.control.reference import Reference
from sim.execution.executor import ExecutionConfig, ExecutionResult, Executor, RunSession
from sim.execution.record import RunRecord
from sim.teaching.demonstration import Demonstration
from sim.teaching.haptic import HapticMapping
from sim.teaching.recorder import ChunkCallback, Recorder, RecorderConfig

__all__ = ["LiveCommands", "RunListener"]

#: Seconds of samples in one recording chunk handed to ``on_chunk``.
CHUNK_SECONDS = 0.5


class RunListener(Protocol):
    """Receives a live run's news in the simulation thread; must never block."""

    def events(self, run_id: int, events: list[dict[str, Any]]) -> None: ...

    def progress(self, run_id: int, fraction: float) -> None: ...

    def done(self, run_id: int, result: ExecutionResult) -> None: ...

    def aborted(self, run_id: int, reason: str, record: RunRecord | None) -> None: ...


@dataclass(eq=False)
class LiveRun:
    """A real-time run in the live cell (owned by the simulation thread)."""

    run_id: int
    session: RunSession
    listener: RunListener
    keep_disturbance: bool = False
    sent_events: int = 0
    ticks: int = 0


@dataclass(eq=False)
class LiveRecording:
    """The open recording (owned by the simulation thread)."""

    demo_id: int
    recorder: Recorder
    on_shutdown: Callable[[Demonstration | None], None]


class LiveCommands:
    """Teaching, recording and run commands; see the module doc."""

    cell: Cell
    haptic: HapticMapping
    command_ticks: Timings
    _tick: int
    _run: LiveRun | None
    _recording: LiveRecording | None
    #: Cell time the fixture's vibration stops at (requested), and whether a run that
    #: ended kept its disturbance going (``keep_disturbance``).
    _stop_at: float | None
    _kept: bool
    _dt: float
    #: ``call(fn, timeout=...)`` runs ``fn()`` in the simulation thread (:meth:`SimThread.call`).
    call: Callable[..., Any]

    # -- state (in the simulation thread) ------------------------------------------

    def _idle(self) -> bool:
        """(In the simulation thread) nothing but the physics could move the cell: no run,
        no recording, no held handle, no fixture motion (the loop may sleep)."""
        return (
            self._run is None
            and self._recording is None
            and not self.haptic.held
            and self._stop_at is None
            and self.cell.disturbance.kind == "none"
        )

    # -- ending live work (in the simulation thread) ---------------------------------

    def _fail_current(self, reason: str) -> None:
        """(In the simulation thread) a tick failed: abort the live run, hand back the
        recording."""
        run, self._run = self._run, None
        if run is not None:
            self.cell.set_force_feedforward(None)
            run.listener.aborted(run.run_id, reason, None)
        rec, self._recording = self._recording, None
        if rec is not None:
            rec.on_shutdown(self._partial(rec))

    @staticmethod
    def _partial(rec: LiveRecording) -> Demonstration | None:
        try:
            return rec.recorder.stop()
        except Exception:  # noqa: BLE001 - fewer than 2 samples: nothing to keep
            return None

    def _end_at_shutdown(self) -> None:
        """(In the simulation thread, as it ends) abort a live run, hand back a recording."""
        run, self._run = self._run, None
        if run is not None:
            try:
                record = run.session.rec.finish()
            except Exception:  # noqa: BLE001
                record = None
            events = run.session.rec.events
            if len(events) > run.sent_events:
                run.listener.events(run.run_id, [dict(e) for e in events[run.sent_events :]])
            run.listener.aborted(run.run_id, "the studio was shut down during the run", record)
        rec, self._recording = self._recording, None
        if rec is not None:
            rec.on_shutdown(self._partial(rec))

    # -- checks (in the simulation thread) -------------------------------------------

    def _no_run(self, action: str) -> None:
        if self._run is not None:
            raise Conflict(
                f"run {self._run.run_id} is executing in the live cell; {action} is not "
                f"possible until it ends (POST /api/runs/{self._run.run_id}/stop)"
            )

    def _no_recording(self, action: str, then: str) -> None:
        if self._recording is not None:
            raise Conflict(
                f"demonstration {self._recording.demo_id} is being recorded; {action} {then}"
            )

    # -- teaching ----------------------------------------------------------------------

    def grab(self, handle: np.ndarray | None = None) -> np.ndarray:
        """Hold the handle at ``handle`` (3,) [m] (default: at the TCP target); returns the
        anchor target (3,) [m]."""

        def do() -> np.ndarray:
            self._no_run("teaching")
            self.haptic.grab(self.cell.target if handle is None else handle)
            return self.cell.target

        return self.call(do)

    def move(self, handle: np.ndarray) -> MoveResult:
        """Move the held handle to ``handle`` (3,) [m]; see :class:`MoveResult`."""
        queued = self._tick

        def do() -> MoveResult:
            self._no_run("teaching")
            target = self.haptic.move(handle)
            self.command_ticks.add(float(self._tick - queued))
            return MoveResult(
                target=np.array(target),
                clipped=self.haptic.clipped,
                queued_tick=queued,
                applied_tick=self._tick,
            )

        return self.call(do)

    def release(self) -> bool:
        """Let go of the handle; returns whether it was held."""
        return self.call(self.haptic.release)

    def set_scale(self, scale: float) -> float:
        def do() -> float:
            self.haptic.set_scale(scale)
            return self.haptic.scale

        return self.call(do)

    def reset(self) -> CellState:
        """Back to the home pose (refused while recording or running)."""

        def do() -> CellState:
            self._no_run("a reset")
            self._no_recording("stop the recording", "before resetting the cell")
            self.haptic.release()
            self._stop_at, self._kept = None, False
            return self.cell.reset()

        return self.call(do)

    def set_fixture_pose(self, pose: FixturePose) -> CellState:
        """Move the jack to ``pose`` (the cell is reset: the plug may sit in the old jack);
        refused while recording or running."""

        def do() -> CellState:
            self._no_run("moving the jack")
            self._no_recording("stop the recording", "before moving the jack")
            self.haptic.release()
            self._stop_at, self._kept = None, False
            return self.cell.set_fixture_pose(pose)

        return self.call(do)

    def replace_cell(
        self, cell: Cell, on_swap: Callable[[Cell], None] | None = None, timeout: float = 60.0
    ) -> None:
        """Make ``cell`` (built by the caller, for another task) the live cell; the old
        one is dropped. Refused (:class:`Conflict`) while a run or a recording uses the
        live cell. ``on_swap(cell)`` runs in this thread right after the swap, before the
        next tick (the 3-D view rebuilds its scene there, so no frame of the new cell
        reaches the old scene); the loop re-syncs to the wall clock after it."""

        def do() -> None:
            self._no_run("changing the live cell's task")
            self._no_recording(
                "changing the live cell's task is", "not possible until POST /api/recordings/stop"
            )
            self.haptic.release()
            scale = self.haptic.scale
            self.cell = cell
            self.haptic = HapticMapping(cell, self.haptic.config)
            self.haptic.set_scale(scale)
            self._dt = float(cell.config.timestep)
            self._stop_at, self._kept = None, False
            if on_swap is not None:
                on_swap(cell)

        self.call(do, timeout)

    def check_idle(self, action: str) -> None:
        """Raise :class:`Conflict` if a live run or a recording is active."""

        def do() -> None:
            self._no_run(action)
            self._no_recording(f"{action} is", "not possible until POST /api/recordings/stop")

        self.call(do)

    # -- recording ---------------------------------------------------------------------

    def start_recording(
        self,
        demo_id: int,
        *,
        rate: float,
        source: str,
        on_chunk: ChunkCallback,
        on_shutdown: Callable[[Demonstration | None], None],
        meta: dict[str, Any] | None = None,
    ) -> None:
        """Start recording demonstration ``demo_id`` (the first sample is taken now).

        ``on_chunk`` receives every 0.5 s the new samples (in this thread: hand
        them on, never block); ``on_shutdown`` gets the partial demonstration if
        the studio stops while recording.
        """

        def do() -> None:
            self._no_run("recording")
            if self._recording is not None:
                raise Conflict(
                    f"demonstration {self._recording.demo_id} is already being recorded; "
                    "POST /api/recordings/stop first"
                )
            recorder = Recorder(
                self.cell,
                RecorderConfig(rate=rate, chunk_seconds=CHUNK_SECONDS),
                on_chunk=on_chunk,
                haptic=self.haptic,
            )
            recorder.start(rate=rate, source=source, meta=meta)
            self._recording = LiveRecording(demo_id, recorder, on_shutdown)

        self.call(do)

    def stop_recording(self) -> tuple[int, Demonstration]:
        """Stop the recording; returns ``(demo_id, demonstration)``. The last samples
        go to ``on_chunk`` first.

        Raises:
            Conflict: nothing is being recorded.
            RecorderError: fewer than 2 samples (the recording is dropped).
        """

        def do() -> tuple[int, Demonstration]:
            rec = self._recording
            if rec is None:
                raise Conflict("nothing is being recorded; POST /api/recordings/start first")
            try:
                demo = rec.recorder.stop()
            finally:
                if not rec.recorder.recording:
                    self._recording = None
            return rec.demo_id, demo

        return self.call(do)

    # -- runs --------------------------------------------------------------------------

    def start_run(
        self,
        run_id: int,
        reference: Reference,
        config: ExecutionConfig,
        disturbance: Disturbance,
        listener: RunListener,
        *,
        keep_disturbance: bool = False,
    ) -> None:
        """Begin executing ``reference`` in the live cell (the cell is reset first);
        the run advances one tick per loop pass, in real time. When it ends, its
        disturbance stops (a vibration at its next zero crossing) unless
        ``keep_disturbance``."""

        def do() -> None:
            self._no_run("another run")
            self._no_recording("stop the recording", "before executing a run")
            self.haptic.release()
            session = Executor(self.cell, reference, config).start(disturbance)
            self._stop_at, self._kept = None, False
            self._run = LiveRun(run_id, session, listener, keep_disturbance)

        self.call(do)

    # -- the fixture ---------------------------------------------------------------------

    def stop_disturbance(self) -> dict[str, Any]:
        """Stop the fixture's vibration at its next zero crossing (at most half a period
        from now; refused during a run, which owns its disturbance). A shift, or no
        disturbance, has nothing to stop. Returns the fixture's state
        (:func:`~app.live.fixture.fixture_info`)."""

        def do() -> dict[str, Any]:
            self._no_run("stopping the fixture's disturbance")
            self._request_rest()
            return self._fixture()

        return self.call(do)

    def _request_rest(self) -> None:
        """(In the simulation thread) schedule the vibration's stop, if any."""
        self._kept = False
        stop_at = rest_time(self.cell.disturbance, float(self.cell.data.time))
        if stop_at is not None and (self._stop_at is None or stop_at < self._stop_at):
            self._stop_at = stop_at

    def _fixture(self, offset: float | None = None) -> dict[str, Any]:
        """(In the simulation thread) the fixture's state; ``offset`` [m] when known."""
        c = self.cell
        if offset is None:
            offset = float(c.state().fixture_offset)
        return fixture_info(c.disturbance, float(c.data.time), offset, self._stop_at, self._kept)

    def stop_run(self, run_id: int, reason: str = "stopped by the user") -> bool:
        """Ask the live run ``run_id`` for a safe stop (hold, then back off); returns
        False when that run is not executing here."""

        def do() -> bool:
            run = self._run
            if run is None or run.run_id != run_id:
                return False
            run.session.request_stop(reason)
            return True

        return self.call(do)
