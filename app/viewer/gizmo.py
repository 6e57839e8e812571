"""The browser gizmo is the haptic device: per-client transform controls at the TCP.

Every connected browser gets its own translation gizmo (rotations disabled,
drawn over the geometry) at the TCP. For the client holding control
(:class:`~app.viewer.control.ControlLock`):

* drag start (grab = hold): :meth:`SimThread.grab` anchors the gizmo
  position to the current TCP target;
* drag updates: :meth:`SimThread.move` sets
  ``target = target_at_hold + scale * (gizmo - gizmo_at_hold)`` (the haptic
  mapping of :mod:`sim.teaching.haptic`);
* drag end (release = clutch): :meth:`SimThread.release`; the gizmo snaps
  back to the TCP.

Drags of the other clients are ignored and snapped back. Whenever a gizmo is
not being dragged it follows the TCP (:meth:`HapticGizmos.follow`, called by
the view loop), so it snaps back when the robot moves by other means (runs,
reset, REST teaching).

viser delivers gizmo events to an ``async`` callback in its event loop, in
order; the callback only queues them. One worker thread applies them to the
simulation thread in order, coalescing superseded moves, so a slow reply
never blocks viser and a backlog never replays stale positions. Positions are
(3,) in the base frame [m].
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import viser

from app.live import SimThread
from app.viewer.control import ControlLock

log = logging.getLogger("lfd_studio.gizmo")

__all__ = ["GIZMO_SCALE", "DragReport", "HapticGizmos"]

#: Size of the gizmo's arrows [m].
GIZMO_SCALE = 0.05
#: A gizmo that is not dragged is moved to the TCP once they differ by this much [m].
FOLLOW_TOL = 1e-4

#: notify(client_id, title, body, color)
Notify = Callable[[int, str, str, str], None]


@dataclass(frozen=True, kw_only=True)
class DragReport:
    """The holder's latest drag, as applied by the simulation thread.

    Attributes:
        client_id: the dragging client.
        handle_delta: (3,) gizmo displacement since the grab [m].
        target_delta: (3,) TCP target displacement since the grab [m]
            (``scale * handle_delta`` unless clipped to the workspace).
        scale: haptic scale in force.
        clipped: the target was clipped to the workspace.
        moves: moves applied in this drag.
    """

    client_id: int
    handle_delta: np.ndarray
    target_delta: np.ndarray
    scale: float
    clipped: bool
    moves: int


@dataclass(eq=False)
class _Gizmo:
    handle: viser.TransformControlsHandle
    dragging: bool = False  # a local drag is in progress in that browser
    shown: np.ndarray | None = None  # position we last sent (None: resend)


@dataclass(eq=False)
class _Drag:
    client_id: int
    handle0: np.ndarray
    target0: np.ndarray
    moves: int = 0


@dataclass(eq=False)
class _Event:
    client_id: int
    phase: str
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))


class HapticGizmos:
    """The gizmos of all clients and the worker that applies the holder's drags.

    Args:
        sim: the live simulation thread.
        control: who holds control.
        notify: shows a message to one client (title, body, colour).
    """

    def __init__(self, sim: SimThread, control: ControlLock, notify: Notify) -> None:
        self._sim, self._control, self._notify = sim, control, notify
        self._gizmos: dict[int, _Gizmo] = {}
        self._queue: queue.SimpleQueue[_Event | None] = queue.SimpleQueue()
        self._drag: _Drag | None = None
        #: The latest drag of the holder (None before the first one).
        self.last_drag: DragReport | None = None
        self.ignored = 0  #: drags refused (no control, or a run executing)
        self._thread = threading.Thread(target=self._work, name="lfd-gizmo", daemon=True)
        self._thread.start()

    # -- clients (viser's threads) -----------------------------------------------------

    def attach(self, client: viser.ClientHandle, position: np.ndarray) -> None:
        """Give ``client`` its gizmo at ``position`` (3,) [m]."""
        handle = client.scene.add_transform_controls(
            "/gizmo",
            scale=GIZMO_SCALE,
            disable_rotations=True,
            depth_test=False,
            position=np.asarray(position, dtype=float),
        )
        giz = _Gizmo(handle, shown=np.array(position, dtype=float))
        cid = client.client_id

        @handle.on_update
        async def _(event: viser.TransformControlsEvent) -> None:
            if event.phase == "start":
                giz.dragging = True
            elif event.phase == "end":
                giz.dragging, giz.shown = False, None  # the view loop snaps it back
            self._queue.put(_Event(cid, event.phase, np.array(event.target.position, float)))

        self._gizmos[cid] = giz

    def detach(self, client_id: int) -> None:
        """A client left: forget its gizmo, end its drag."""
        if self._gizmos.pop(client_id, None) is not None:
            self._queue.put(_Event(client_id, "end"))

    def follow(self, tcp: np.ndarray) -> None:
        """Move every gizmo that is not being dragged to the TCP ``tcp`` (3,) [m]."""
        for giz in list(self._gizmos.values()):
            if giz.dragging:
                continue
            if giz.shown is None or np.abs(giz.shown - tcp).max() > FOLLOW_TOL:
                giz.shown = np.array(tcp, dtype=float)
                giz.handle.position = giz.shown

    @property
    def dragging(self) -> int | None:
        """The client whose drag drives the robot now, or None."""
        drag = self._drag
        return None if drag is None else drag.client_id

    def stop(self) -> None:
        self._queue.put(None)
        self._thread.join(5.0)

    # -- the worker ----------------------------------------------------------------------

    def _work(self) -> None:
        while True:
            batch = [self._queue.get()]
            while True:
                try:
                    batch.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            for event in _coalesce(batch):
                if event is None:
                    return
                try:
                    self._apply(event)
                except Exception:  # noqa: BLE001 - the worker must survive anything
                    log.exception("gizmo event failed")

    def _apply(self, ev: _Event) -> None:
        if ev.phase == "start":
            self._start(ev)
        elif ev.phase == "update":
            self._move(ev)
        elif ev.phase == "end":
            drag, self._drag = self._drag, None
            if drag is not None and drag.client_id == ev.client_id:
                self._sim.release()
            elif drag is not None:
                self._drag = drag  # another client's drag goes on

    def _start(self, ev: _Event) -> None:
        if not self._control.has(ev.client_id):
            self.ignored += 1
            holder = self._control.holder
            who = holder or "nobody"
            self._notify(
                ev.client_id,
                "Watching",
                f"{who} has control: your drag does not move the robot (press Take control "
                "when it is free)",
                "yellow",
            )
            return
        if self._drag is not None and self._drag.client_id != ev.client_id:
            return
        try:
            target0 = self._sim.grab(ev.position)
        except Exception as exc:  # noqa: BLE001 - refused (a run executes): tell the user
            self.ignored += 1
            self._notify(ev.client_id, "Teaching refused", str(exc), "red")
            return
        self._drag = _Drag(ev.client_id, ev.position.copy(), np.asarray(target0, float))

    def _move(self, ev: _Event) -> None:
        drag = self._drag
        if drag is None or drag.client_id != ev.client_id:
            return
        if not self._control.has(ev.client_id):
            self._drag = None
            self._sim.release()
            return
        try:
            result = self._sim.move(ev.position)
        except Exception as exc:  # noqa: BLE001 - released meanwhile (run, reset)
            self._drag = None
            self._notify(ev.client_id, "Drag ended", str(exc), "yellow")
            return
        drag.moves += 1
        self.last_drag = DragReport(
            client_id=ev.client_id,
            handle_delta=ev.position - drag.handle0,
            target_delta=np.asarray(result.target) - drag.target0,
            scale=self._sim.snapshot().scale,
            clipped=result.clipped,
            moves=drag.moves,
        )


def _coalesce(batch: list[_Event | None]) -> list[_Event | None]:
    """Drop every update immediately followed by a newer update of the same client."""
    out: list[_Event | None] = []
    for event in batch:
        prev = out[-1] if out else None
        if (
            event is not None
            and prev is not None
            and event.phase == prev.phase == "update"
            and event.client_id == prev.client_id
        ):
            out[-1] = event
        else:
            out.append(event)
    return out
