"""The studio inside the viser view: overlays, the haptic gizmo, the panel, the view loop.

:class:`StudioGui` is created by the FastAPI lifespan next to the scene
(:mod:`app.viewer.scene`) and stopped before it. It gives every browser that
connects a gizmo (:mod:`app.viewer.gizmo`) and a panel (:mod:`app.viewer.panel`),
hands control to the first one while nobody holds it (:mod:`app.viewer.control`),
collapses the panel of the studio page's embedded view
(:func:`~app.viewer.display.is_embedded`), and runs the *view loop*: a thread that
reads :meth:`SimThread.snapshot` at 30 Hz (never called by, and never slowing, the
simulation thread) and

* every frame: moves the force arrow and the spring line (:mod:`app.viewer.overlays`),
  lets idle gizmos follow the TCP, samples the force for the plot, and warns
  every browser when the force reaches the limit; moves the cameras that follow
  the plug and the animated preview plug (:mod:`app.viewer.display`);
* at 10 Hz: shows the jack gizmos (:mod:`app.viewer.fixture_gizmo`) unless a run or
  a recording is active, at the live pose; when the jack moved, redescribes the
  model, redraws a shown tube and refocuses new browsers' starting camera;
  advances the background work (:meth:`StudioActions.poll`), applies
  the arm's look and redraws the panels' text;
* at 5 Hz: sends the Fx/Fy/Fz plot of the last 10 s;
* at 1 Hz: re-reads the store's lists (sessions, demonstrations, models).
"""

from __future__ import annotations

import logging
import threading
import time
import warnings
from collections import deque

import numpy as np
import viser

from app.live import Timings
from app.services.studio import Studio
from app.viewer.actions import StudioActions
from app.viewer.camera import CAMERA_DIRECTION
from app.viewer.control import ControlLock
from app.viewer.display import Display, embed_seat, is_embedded
from app.viewer.fixture_gizmo import FixtureGizmos
from app.viewer.gizmo import HapticGizmos
from app.viewer.overlays import Overlays
from app.viewer.panel import ClientPanel
from app.viewer.preview import ReferencePreview, plug_mesh
from sim.teaching.feedback import FeedbackThresholds

log = logging.getLogger("lfd_studio.gui")
# A redraw racing a browser's disconnect queues to a closed connection; viser drops it.
warnings.filterwarnings("ignore", message="Queued a .* on a closed connection")

__all__ = ["PLOT_SECONDS", "VIEW_HZ", "StudioGui"]

#: View loop rate [Hz] (viser drops superseded frames; never above 60).
VIEW_HZ = 30.0
#: Span of the force plot [s].
PLOT_SECONDS = 10.0
#: Shortest time between two force-limit warnings [s].
WARN_PERIOD_S = 3.0


def force_offset(distance: float = 0.045) -> np.ndarray:
    """Where the live force arrow starts relative to the TCP: ``distance`` [m] towards
    the starting camera, horizontally (clear of the 30 mm F/T adapter), (3,) [m]."""
    d = np.array([*CAMERA_DIRECTION[:2], 0.0])
    return distance * d / np.linalg.norm(d)


class StudioGui:
    """Everything the studio adds to its viser server (see the module doc).

    Args:
        st: the running studio (its ``viser_server`` must be set).
    """

    def __init__(self, st: Studio) -> None:
        server: viser.ViserServer = st.viser_server
        self.st, self.server = st, server
        self.control = ControlLock(st.lease)
        self.overlays = Overlays(server, force_offset=force_offset())
        self.gizmos = HapticGizmos(st.sim, self.control, self.notify)
        self.jack_gizmos = FixtureGizmos(st, self.control, self.notify)
        cell = st.sim.cell
        self.preview = ReferencePreview(server, plug_mesh(cell.model, cell.tcp_site))
        # the presets frame the live mouth (the jack may move)
        self.display = Display(
            st.scene, self.overlays, self.preview, lambda: st.sim.cell.jack_frame().origin
        )
        self._pose = cell.fixture_pose
        self.actions = StudioActions(st, self.overlays, self.notify_all, self.preview)
        self._panels: dict[int, ClientPanel] = {}
        self._plot: deque[tuple[float, float, float, float]] = deque(
            maxlen=int(PLOT_SECONDS * VIEW_HZ)
        )
        self._limit_since = -1e9
        self._was_limit = False
        self.frames = 0
        self.frame_time = Timings()  #: CPU time of one view frame [s] (this thread's work)
        self._stop = threading.Event()
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self._thread = threading.Thread(target=self._loop, name="lfd-view", daemon=True)
        self._thread.start()

    # -- clients -------------------------------------------------------------------------

    def _connect(self, client: viser.ClientHandle) -> None:
        cid = client.client_id
        self.control.seat(cid, embed_seat(self.server, client))  # the page's own seat
        self.control.take(cid)  # the first browser drives while nobody else does
        if is_embedded(self.server, client):  # the page's view: the 3-D view first
            client.gui.main_panel.minimize()
        self._panels[cid] = ClientPanel(
            client,
            self.actions,
            self.control,
            self.notify,
            self.display,
            self.jack_gizmos.last_error,
        )
        self.gizmos.attach(client, self.st.sim.snapshot().state.tcp_position)
        self.jack_gizmos.attach(client)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        cid = client.client_id
        self._panels.pop(cid, None)
        self.gizmos.detach(cid)
        self.jack_gizmos.detach(cid)
        self.control.forget(cid)

    def notify(self, client_id: int, title: str, body: str, color: str = "blue") -> None:
        """A notification in one browser (closes itself after 10 s)."""
        client = self.server.get_clients().get(client_id)
        if client is not None:  # notifications are plain text: drop markdown emphasis
            text = body.replace("**", "").replace("  \n", " ")
            client.add_notification(title, text, color=color, auto_close_seconds=10.0)  # type: ignore[arg-type]

    def notify_all(self, title: str, body: str, color: str = "blue") -> None:
        for cid in list(self.server.get_clients()):
            self.notify(cid, title, body, color)

    # -- the view loop ------------------------------------------------------------------------

    def _loop(self) -> None:
        period = 1.0 / VIEW_HZ
        due = time.monotonic()
        while not self._stop.is_set():
            due += period
            delay = due - time.monotonic()
            if delay < -period:  # fell behind (a stall): do not race to catch up
                due = time.monotonic()
            elif delay > 0 and self._stop.wait(delay):
                return
            c0 = time.thread_time()
            try:
                self._frame()
            except Exception:  # noqa: BLE001 - a view problem must not end the view
                log.exception("view frame failed")
            self.frame_time.add(time.thread_time() - c0)
            self.frames += 1

    def _frame(self) -> None:
        snap = self.st.sim.snapshot()
        s, fb = snap.state, snap.feedback
        self.overlays.update_feedback(s.tcp_position, s.target, fb)
        self.gizmos.follow(s.tcp_position)
        self.preview.advance(1.0 / VIEW_HZ)
        for panel in list(self._panels.values()):
            if panel.following:
                self.display.follow(panel.client, s.tcp_position)
        f = fb.force
        self._plot.append((snap.sim_clock, float(f[0]), float(f[1]), float(f[2])))
        self._warn(fb.magnitude, fb.warning)
        n = self.frames
        if n % 30 == 0:
            self.actions.refresh_lists()
        if n % 3 == 0:
            self._jack(snap.mode)
            self.actions.poll()
            self.display.sync()
            text = self.overlays.describe()
            for panel in list(self._panels.values()):
                panel.refresh(snap, self.gizmos.last_drag, text)
        if n % 6 == 0:
            data = self._plot_data()
            for panel in list(self._panels.values()):
                panel.set_plot(data)

    def _jack(self, mode: str) -> None:
        """The jack gizmos (shown unless busy, at the live pose); when the jack moved,
        the model line, a shown tube and new browsers' starting camera follow it."""
        self.jack_gizmos.sync(mode)
        pose = self.st.sim.cell.fixture_pose
        if pose == self._pose:
            return
        self._pose = pose
        self.actions.pose_changed()
        scene = getattr(self.st, "scene", None)
        if scene is not None:
            scene.refocus(self.st.sim.cell.jack_frame().origin)

    def _plot_data(self) -> tuple[np.ndarray, ...]:
        a = np.array(self._plot, dtype=np.float64).reshape(-1, 4)
        if a.shape[0] < 2:
            a = np.zeros((2, 4))
        t = a[:, 0] - a[-1, 0]
        return (t, a[:, 1], a[:, 2], a[:, 3])

    def _warn(self, magnitude: float, warning: bool) -> None:
        now = time.monotonic()
        if warning and not self._was_limit and now - self._limit_since >= WARN_PERIOD_S:
            self._limit_since = now
            limit = FeedbackThresholds().limit
            self.notify_all(
                "Force above the limit",
                f"|F| = {magnitude:.1f} N ≥ {limit:g} N: back off (raise the gizmo or lower "
                "the scale)",
                "red",
            )
        self._was_limit = warning

    def stop(self) -> None:
        """Stop the view loop and the gizmo worker (the server is stopped by its owner)."""
        self._stop.set()
        self._thread.join(5.0)
        self.gizmos.stop()
        self.jack_gizmos.stop()
