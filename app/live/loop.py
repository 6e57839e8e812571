"""The simulation thread: the one owner of the live cell's ``MjData``.

One thread steps the live :class:`~sim.cell.core.Cell` in real time and owns
everything that touches its data: the :class:`~sim.teaching.haptic.HapticMapping`
(teaching), the :class:`~sim.teaching.recorder.Recorder` (while recording) and the
live :class:`~sim.execution.executor.RunSession` (while a real-time run executes).
HTTP handlers and viser callbacks never step physics: they call the methods
of :class:`SimThread`, which queue a command and wait for its reply, and they
read the latest immutable :class:`~app.live.snapshot.Snapshot`. The
commands live in :mod:`app.live.commands`, the snapshot in
:mod:`app.live.snapshot`; this module is the loop and its pacing.

Pacing (the scheme of MuJoCo's viewer ``_physics_loop``): the loop keeps a
sync point (wall clock, simulated clock). Whenever the simulated clock is
behind the wall clock since that point it steps one *tick*, a chunk of
:data:`CHUNK_STEPS` physics steps (10 ms at 1 kHz control); when it is ahead
it waits on the command queue until the wall clock catches up, applying any
command the moment it arrives (commands are always applied between ticks, so
a handle move lands before the next tick: ``handle_to_target_ticks`` is 0 or
1). If it falls more than :data:`RESYNC_LAG_S` behind (the machine stalled),
it re-syncs instead of racing to catch up, and counts the re-sync.

An idle cell whose arm has settled sleeps (:mod:`app.live.sleep`): its ticks
advance the clocks without stepping the physics, until a command wakes it.

After every tick (100 Hz) and after every command it publishes a new
:class:`Snapshot` under a lock; every :data:`SCENE_PERIOD_S` of wall time it
hands a copy of the body poses to the viser scene (:class:`ScenePush`, the viewer's), whose
own thread pushes them to the browsers; ``scene_push_ms`` is the CPU cost of
that push per frame (``scene_push_wall_ms`` its wall time), and
``scene_handoff_ms`` this thread's share.

The thread never writes to the store: recording chunks and run events go to
callbacks that hand them to :class:`~app.services.jobs.StoreWriter` without blocking.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any, Protocol

import mujoco

from app.errors import ServiceUnavailable
from app.live.commands import LiveCommands, LiveRecording, LiveRun
from app.live.fixture import steps_until
from app.live.sleep import SleepGate
from app.live.snapshot import RealtimeMeter, Snapshot, Timings, slept, take_snapshot
from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from sim.teaching.haptic import HapticConfig, HapticMapping

log = logging.getLogger("lfd_studio.sim")

__all__ = ["CHUNK_STEPS", "RESYNC_LAG_S", "SCENE_PERIOD_S", "ScenePush", "SimThread"]

#: Physics steps per tick (10 ms of simulated time at the 1 kHz control rate).
CHUNK_STEPS = 10
#: Largest lag behind the wall clock before the loop re-syncs instead of catching up [s].
RESYNC_LAG_S = 0.1
#: Period of the scene pushes to viser (30 Hz) [s].
SCENE_PERIOD_S = 1.0 / 30.0
#: How long a caller waits for the simulation thread to answer a command [s].
COMMAND_TIMEOUT_S = 5.0
#: Run progress is reported to the listener every this many ticks.
_PROGRESS_TICKS = 25

_Item = tuple[Callable[[], Any], Future[Any], int]


class ScenePush(Protocol):
    """What the simulation thread needs of the 3-D view (the viewer's scene)."""

    def offer(self, data: mujoco.MjData) -> None:
        """Take a copy of ``data``'s poses for the next frame (fast; never blocks long)."""


class SimThread(LiveCommands):
    """The live simulation: start with :meth:`start`, stop with :meth:`stop`.

    Args:
        cell: the live cell (built here when None); only this thread steps it.
        scene: optional 3-D view fed at 30 Hz from this thread's copy of the data.
    """

    def __init__(self, cell: Cell | None = None, scene: ScenePush | None = None) -> None:
        self.cell = cell or Cell()
        self.scene = scene
        self.haptic = HapticMapping(self.cell, HapticConfig())
        self._dt = float(self.cell.config.timestep)
        self._queue: queue.SimpleQueue[_Item | None] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None
        self._tick = 0
        self._steps = 0
        self._run: LiveRun | None = None
        self._recording: LiveRecording | None = None
        self._stop_at: float | None = None
        self._kept = False
        self._last_scene = 0.0
        self._resyncs = 0
        self._lag = 0.0
        self._sim_clock = 0.0
        self._meter = RealtimeMeter()
        self.sleep = SleepGate()
        self.tick_time = Timings()
        self.scene_time = Timings()  # this thread's share of a scene frame (the hand-off)
        self.command_ticks = Timings()  # ticks from queueing a handle move to its effect
        self.errors = 0
        self._snapshot = self._make_snapshot()

    # -- lifecycle ------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._main, name="lfd-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the loop; a live run is aborted and an open recording handed back
        (their ``aborted`` / ``on_shutdown`` callbacks run in this thread)."""
        if self._thread is None:
            return
        self._stopping.set()
        self._queue.put(None)
        self._thread.join(timeout)
        self._thread = None

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # -- reading --------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        """The latest snapshot (published at >= 100 Hz while running)."""
        with self._lock:
            return self._snapshot

    @property
    def run_id(self) -> int | None:
        run = self._run
        return None if run is None else run.run_id

    @property
    def recording_id(self) -> int | None:
        rec = self._recording
        return None if rec is None else rec.demo_id

    def stats(self) -> dict[str, Any]:
        """Diagnostics of the loop: tick cost, scene push cost, command latency, re-syncs."""
        snap = self.snapshot()
        return {
            "alive": self.alive,
            "tick": snap.tick,
            "steps": snap.steps,
            "sim_clock_s": round(snap.sim_clock, 4),
            "realtime": snap.realtime,
            "resyncs": self._resyncs,
            "sleeping": self.sleep.sleeping,
            "slept_ticks": self.sleep.slept_ticks,
            "errors": self.errors,
            "tick_ms": self.tick_time.summary(),
            "scene_handoff_ms": self.scene_time.summary(),
            "scene_push_ms": _scene_timings(self.scene, "update_time"),
            "scene_push_wall_ms": _scene_timings(self.scene, "update_wall"),
            "command_ticks": self.command_ticks.summary("ticks", 1.0),
            "chunk_steps": CHUNK_STEPS,
            "scene_hz": round(1.0 / SCENE_PERIOD_S, 2),
        }

    # -- commands (any thread) -----------------------------------------------------

    def call(self, fn: Callable[[], Any], timeout: float = COMMAND_TIMEOUT_S) -> Any:
        """Run ``fn()`` in the simulation thread between two ticks; return its result.

        Raises:
            ServiceUnavailable: the thread is not running or did not answer in time.
            Whatever ``fn`` raised.
        """
        if not self.alive:
            raise ServiceUnavailable("the simulation thread is not running")
        fut: Future[Any] = Future()
        self._queue.put((fn, fut, self._tick))
        try:
            return fut.result(timeout)
        except FutureTimeout:
            raise ServiceUnavailable(
                f"the simulation thread did not answer within {timeout:g} s"
            ) from None

    # -- the loop ------------------------------------------------------------------

    def _main(self) -> None:
        sync_wall, sync_sim = time.perf_counter(), 0.0
        sim_clock = 0.0
        self._meter.restart()
        while not self._stopping.is_set():
            now = time.perf_counter()
            lead = (sim_clock - sync_sim) - (now - sync_wall)
            self._lag = max(0.0, -lead)
            if lead > 0.0:
                self._wait(lead)
                continue
            if -lead > RESYNC_LAG_S:
                sync_wall, sync_sim = now, sim_clock
                self._resyncs += 1
            self._drain()
            asleep = self.sleep.sleeping
            t0 = time.perf_counter()
            steps = self._sleep_step() if asleep else self._step()
            sim_clock += steps * self._dt
            self._tick += 1
            self._steps += steps
            self._sim_clock = sim_clock
            if asleep:
                self._publish_slept()
            else:
                self.tick_time.add(time.perf_counter() - t0)
                self._publish()
                self.sleep.after_tick(self._idle(), self.cell.data.qvel)
            if self.scene is not None and now - self._last_scene >= SCENE_PERIOD_S:
                self._last_scene = now
                self._push_scene()
        self._shutdown()

    def _wait(self, seconds: float) -> None:
        """Sleep up to ``seconds``, applying commands the moment they arrive."""
        deadline = time.perf_counter() + seconds
        while not self._stopping.is_set():
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0:
                return
            try:
                item = self._queue.get(timeout=remaining)
            except queue.Empty:
                return
            if item is None:
                return
            self._apply(item)

    def _drain(self) -> None:
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            if item is None:
                return
            self._apply(item)

    def _apply(self, item: _Item) -> None:
        fn, fut, _ = item
        if not fut.set_running_or_notify_cancel():
            return
        self.sleep.wake()
        try:
            result = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            self._publish()
            fut.set_exception(exc)
            return
        self._publish()  # before the reply: the caller's next read sees the effect
        fut.set_result(result)

    def _step(self) -> int:
        """One tick; returns the physics steps taken."""
        t_before = self.cell.data.time
        try:
            if self._run is not None:
                self._tick_run(self._run)
            else:
                self._advance(CHUNK_STEPS)
        except Exception as exc:  # noqa: BLE001 - the loop must survive anything
            self.errors += 1
            log.exception("simulation tick failed")
            self._fail_current(f"the simulation failed: {type(exc).__name__}: {exc}")
            self.cell.reset()
            return CHUNK_STEPS
        steps = round((self.cell.data.time - t_before) / self._dt)
        return steps if steps > 0 else CHUNK_STEPS

    def _sleep_step(self) -> int:
        """A tick asleep: the clock advances, the physics stays; returns the steps."""
        self.cell.idle(CHUNK_STEPS)
        self.sleep.slept_ticks += 1
        return CHUNK_STEPS

    def _advance(self, n: int) -> None:
        """``n`` physics steps outside a run (recording or not); a requested stop of
        the fixture's vibration is applied between the two steps it falls between."""
        advance = self.cell.advance if self._recording is None else self._recording.recorder.advance
        due = steps_until(self._stop_at, float(self.cell.data.time), self._dt, n)
        if due is None:
            advance(n)
            return
        if due > 0:
            advance(due)
        self.cell.set_disturbance(Disturbance())
        self._stop_at = None
        if n > due:
            advance(n - due)

    def _tick_run(self, run: LiveRun) -> None:
        done = run.session.tick()
        run.ticks += 1
        events = run.session.rec.events
        if len(events) > run.sent_events:
            run.listener.events(run.run_id, [dict(e) for e in events[run.sent_events :]])
            run.sent_events = len(events)
        if done:
            self._run = None
            self.cell.set_force_feedforward(None)
            if run.keep_disturbance:
                self._kept = self.cell.disturbance.kind != "none"
            else:
                self._request_rest()
            run.listener.done(run.run_id, run.session.result())
        elif run.ticks % _PROGRESS_TICKS == 0:
            run.listener.progress(run.run_id, run.session.progress)

    def _shutdown(self) -> None:
        """Called in the thread as it ends: refuse the queued commands, abort a live run,
        hand back a recording."""
        self._drain_after_stop()
        self._end_at_shutdown()

    def _drain_after_stop(self) -> None:
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            if item is not None:
                item[1].set_exception(ServiceUnavailable("the studio is shutting down"))

    # -- publishing --------------------------------------------------------------

    def _make_snapshot(self) -> Snapshot:
        run, rec = self._run, self._recording
        state = self.cell.state()
        return take_snapshot(
            state=state,
            haptic=self.haptic,
            tick=self._tick,
            steps=self._steps,
            sim_clock=self._sim_clock,
            realtime=self._meter.figures(self._sim_clock, self._resyncs, self._lag),
            recording=None if rec is None else (rec.demo_id, rec.recorder),
            run=None if run is None else (run.run_id, run.session),
            fixture=self._fixture(state.fixture_offset),
        )

    def _publish(self) -> None:
        snap = self._make_snapshot()
        with self._lock:
            self._snapshot = snap

    def _publish_slept(self) -> None:
        """The last snapshot again with the new counters and clocks (the state stays)."""
        snap = slept(
            self.snapshot(),
            tick=self._tick,
            steps=self._steps,
            sim_clock=self._sim_clock,
            time_s=float(self.cell.data.time),
            realtime=self._meter.figures(self._sim_clock, self._resyncs, self._lag),
        )
        with self._lock:
            self._snapshot = snap

    def _push_scene(self) -> None:
        assert self.scene is not None
        t0 = time.perf_counter()
        try:
            self.scene.offer(self.cell.data)
        except Exception:  # noqa: BLE001 - a view problem must not stop physics
            self.errors += 1
            log.exception("scene hand-off failed")
        self.scene_time.add(time.perf_counter() - t0)


def _scene_timings(scene: object, name: str) -> dict[str, float]:
    timings = getattr(scene, name, None)
    return timings.summary() if isinstance(timings, Timings) else Timings().summary()
