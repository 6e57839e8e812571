"""What the simulation thread publishes: immutable :class:`Snapshot` s and its timings.

:func:`take_snapshot` builds one from the live parts (cell, haptic handle,
recording, run) between two ticks; :class:`RealtimeMeter` keeps the
simulated-over-wall-time ratio of the last second; :class:`Timings` keeps
rolling samples of the loop's costs for the diagnostics.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.cell.core import CellState
from sim.execution.executor import RunSession
from sim.teaching.feedback import ForceFeedback, force_feedback
from sim.teaching.haptic import HapticMapping
from sim.teaching.recorder import Recorder

__all__ = ["MoveResult", "RealtimeMeter", "Snapshot", "Timings", "slept", "take_snapshot"]


@dataclass(frozen=True, kw_only=True)
class MoveResult:
    """Reply to a handle move.

    Attributes:
        target: (3,) the TCP target now in force, base frame [m].
        clipped: the target was clipped to the cell's workspace.
        queued_tick / applied_tick: the tick counter when the move was queued
            and when it took effect (their difference is ``handle_to_target_ticks``).
    """

    target: np.ndarray
    clipped: bool
    queued_tick: int
    applied_tick: int


@dataclass(frozen=True, kw_only=True)
class Snapshot:
    """What the studio shows at one instant (immutable; read it from any thread).

    Attributes:
        tick: ticks stepped since the thread started; steps: physics steps.
        sim_clock: simulated seconds stepped since the thread started (never
            rewinds, unlike ``state.time`` which a cell reset sets to 0) [s].
        wall: ``time.monotonic()`` when the snapshot was taken [s].
        state: the cell's state (TCP pose, force, fixture, depth, latch...).
        feedback: force feedback (magnitude, severity level, haptic stretch).
        mode: "running" (a live run), "recording", "teaching" (handle held) or "idle".
        held, scale, clipped: the haptic handle.
        recording: {"demo_id", "samples", "rate_hz", "duration_s"} or None.
        run: {"run_id", **RunSession.live()} or None.
        realtime: {"ratio", "resyncs", "lag_ms"}: sim over wall time in the last second.
        fixture: the fixture's disturbance now (:func:`app.live.fixture.fixture_info`).
    """

    tick: int
    steps: int
    sim_clock: float
    wall: float
    state: CellState
    feedback: ForceFeedback
    mode: str
    held: bool
    scale: float
    clipped: bool
    recording: dict[str, Any] | None
    run: dict[str, Any] | None
    realtime: dict[str, float]
    fixture: dict[str, Any] = field(default_factory=dict)


class Timings:
    """Rolling timing samples [s] with percentiles in ms."""

    def __init__(self, n: int = 2000) -> None:
        self._v: deque[float] = deque(maxlen=n)
        self.count = 0

    def add(self, seconds: float) -> None:
        self._v.append(seconds)
        self.count += 1

    def summary(self, unit: str = "ms", scale: float = 1e3) -> dict[str, float]:
        """count, median, p95 and max in ``unit`` (values times ``scale``)."""
        if not self._v:
            return {"count": 0, f"median_{unit}": 0.0, f"p95_{unit}": 0.0, f"max_{unit}": 0.0}
        a = np.fromiter(self._v, float) * scale
        return {
            "count": self.count,
            f"median_{unit}": round(float(np.median(a)), 4),
            f"p95_{unit}": round(float(np.percentile(a, 95)), 4),
            f"max_{unit}": round(float(a.max()), 4),
        }


class RealtimeMeter:
    """Simulated seconds over wall seconds across the last second of snapshots."""

    def __init__(self) -> None:
        self._history: deque[tuple[float, float]] = deque(maxlen=128)  # (wall, sim_clock)
        self._history.append((time.monotonic(), 0.0))

    def restart(self) -> None:
        self._history.clear()
        self._history.append((time.monotonic(), 0.0))

    def figures(self, sim_clock: float, resyncs: int, lag: float) -> dict[str, float]:
        """``{"ratio", "resyncs", "lag_ms"}`` after recording ``sim_clock`` [s] now."""
        now = time.monotonic()
        hist = self._history
        hist.append((now, sim_clock))
        while len(hist) > 2 and now - hist[1][0] >= 1.0:
            hist.popleft()
        w0, s0 = hist[0]
        ratio = (sim_clock - s0) / (now - w0) if now - w0 > 0.05 else 1.0
        return {"ratio": round(ratio, 4), "resyncs": float(resyncs), "lag_ms": round(lag * 1e3, 3)}


def _recording_info(demo_id: int, recorder: Recorder) -> dict[str, Any]:
    n, rate = recorder.samples, recorder.rate
    return {"demo_id": demo_id, "samples": n, "rate_hz": rate, "duration_s": max(0, n - 1) / rate}


def take_snapshot(
    *,
    state: CellState,
    haptic: HapticMapping,
    tick: int,
    steps: int,
    sim_clock: float,
    realtime: dict[str, float],
    recording: tuple[int, Recorder] | None,
    run: tuple[int, RunSession] | None,
    fixture: dict[str, Any] | None = None,
) -> Snapshot:
    """A snapshot of the live parts; ``recording`` / ``run``: ``(id, recorder/session)``."""
    if run is not None:
        mode = "running"
    elif recording is not None:
        mode = "recording"
    elif haptic.held:
        mode = "teaching"
    else:
        mode = "idle"
    return Snapshot(
        tick=tick,
        steps=steps,
        sim_clock=sim_clock,
        wall=time.monotonic(),
        state=state,
        feedback=force_feedback(state),
        mode=mode,
        held=haptic.held,
        scale=haptic.scale,
        clipped=haptic.clipped,
        recording=None if recording is None else _recording_info(*recording),
        run=None if run is None else {"run_id": run[0], **run[1].live()},
        realtime=realtime,
        fixture=fixture or {},
    )


def slept(
    prev: Snapshot,
    *,
    tick: int,
    steps: int,
    sim_clock: float,
    time_s: float,
    realtime: dict[str, float],
) -> Snapshot:
    """``prev`` carried forward over ticks the loop slept (:mod:`app.live.sleep`): the
    same state and feedback, with the new counters, clocks (the cell's ``time_s``) and
    real-time figures."""
    return dataclasses.replace(
        prev,
        tick=tick,
        steps=steps,
        sim_clock=sim_clock,
        wall=time.monotonic(),
        state=dataclasses.replace(prev.state, time=time_s),
        realtime=realtime,
    )
