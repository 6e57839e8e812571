"""The jack's planar gizmo: a per-browser transform control on the fixture that moves it.

Every browser gets a gizmo at the jack's mouth (the point its yaw turns about)
that translates only in the table plane and turns only about base z: viser's
``add_transform_controls`` with ``active_axes=(True, True, False)`` (drei's
PivotControls draws an arrow per active axis, a plane slider for each pair of
active axes and a rotation ring about the axis that pair leaves out, so: the x
and y arrows, the xy plane and the ring about z) and no scaling. The gizmo is
oriented with the jack (its x and y arrows are the jack's own axes).

On release the gizmo's pose becomes offsets from the default pose (x, y [mm],
yaw [deg]), clamped to the allowed range (:func:`pose_from_gizmo`), and goes to
:func:`app.services.fixture.set_fixture_pose`, the function ``PUT /api/fixture``
calls, in this module's worker thread (never viser's event loop). A refusal (a
run started meanwhile, or the drag came from a browser without control) is
shown in that browser (a notification, and :attr:`FixtureGizmos.last_error`
for its panel); the gizmo then snaps back to the live pose.

The view loop calls :meth:`FixtureGizmos.sync` with each snapshot: the gizmos
are hidden while a run executes or a recording is under way, and the idle
ones follow the live pose (moved by REST, the panel or another browser).
Positions are (3,) in the base frame [m]; orientations wxyz.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from app.errors import Conflict, error_detail, studio_fault
from app.schemas import FIXTURE_XY_MM, FIXTURE_YAW_DEG, FixturePoseIn
from app.services import fixture
from app.services.core import Core
from app.viewer.control import ControlLock

log = logging.getLogger("lfd_studio.gizmo")

__all__ = ["FIXTURE_GIZMO_SCALE", "FixtureGizmos", "gizmo_pose", "pose_from_gizmo"]

#: Size of the jack gizmo's arrows and ring [m].
FIXTURE_GIZMO_SCALE = 0.06
#: Simulation modes in which the jack cannot move (the gizmo is hidden).
BUSY_MODES = ("running", "recording")
#: A shown gizmo is moved once it differs from the live pose by this much [m] / [rad].
_TOL = 1e-6

#: notify(client_id, title, body, colour)
Notify = Callable[[int, str, str, str], None]


def gizmo_pose(mouth: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The gizmo's (position (3,) [m], wxyz (4,)) for the mouth at ``mouth`` and the
    jack's yaw ``yaw`` [rad] about base z."""
    wxyz = np.array([math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)])
    return np.asarray(mouth, dtype=float).copy(), wxyz


def pose_from_gizmo(
    position: np.ndarray, wxyz: np.ndarray, default_mouth: np.ndarray
) -> dict[str, float]:
    """The fixture pose a released gizmo asks for, clamped to the allowed range.

    Args:
        position: (3,) the gizmo's position, base frame [m] (z is ignored).
        wxyz: (4,) its orientation; only the rotation about base z counts.
        default_mouth: (3,) the mouth at the default pose [m].

    Returns:
        ``{"x_mm", "y_mm", "yaw_deg"}``: offsets from the default pose, each within
        +-:data:`~app.schemas.FIXTURE_XY_MM` mm / +-:data:`~app.schemas.FIXTURE_YAW_DEG` deg.
    """
    w, x, y, z = (float(v) for v in np.asarray(wxyz, dtype=float))
    # yaw of the rotated x axis projected on the table (robust to a tiny tilt)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    d = (np.asarray(position, dtype=float) - np.asarray(default_mouth, dtype=float)) * 1e3
    clamp = lambda v, lim: float(min(lim, max(-lim, v)))  # noqa: E731
    return {
        "x_mm": round(clamp(d[0], FIXTURE_XY_MM), 2),
        "y_mm": round(clamp(d[1], FIXTURE_XY_MM), 2),
        "yaw_deg": round(clamp(math.degrees(yaw), FIXTURE_YAW_DEG), 2),
    }


def live_pose(st: Core) -> tuple[np.ndarray, float, np.ndarray]:
    """The live jack: (mouth (3,) [m], yaw [rad], the default pose's mouth (3,) [m])."""
    cell = st.sim.cell
    pose = cell.fixture_pose
    mouth = cell.jack_frame().origin
    return mouth, pose.yaw, mouth - np.array([pose.x, pose.y, 0.0])


@dataclass(eq=False)
class _Gizmo:
    handle: viser.TransformControlsHandle
    dragging: bool = False
    pending: bool = False  # a release is being applied: do not snap back yet
    shown: tuple[np.ndarray, np.ndarray] | None = None  # pose we last sent (None: resend)


class FixtureGizmos:
    """The jack gizmos of all browsers (see the module doc).

    Args:
        st: the studio (its simulation thread and the fixture service's lock).
        control: who holds control (only the holder moves the jack).
        notify: shows a message to one browser (title, body, colour).
    """

    def __init__(self, st: Core, control: ControlLock, notify: Notify) -> None:
        self._st, self._control, self._notify = st, control, notify
        self._gizmos: dict[int, _Gizmo] = {}
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="lfd-jack")
        self._lock = threading.Lock()
        self.visible = True
        #: The last refusal per browser (shown in its panel), cleared by a success.
        self.last_error: dict[int, str] = {}
        self.moves = 0  #: jack moves applied from a gizmo

    # -- clients (viser's threads) -------------------------------------------------------

    def attach(self, client: viser.ClientHandle) -> None:
        """Give ``client`` its jack gizmo at the live pose."""
        mouth, yaw, _default = live_pose(self._st)
        position, wxyz = gizmo_pose(mouth, yaw)
        handle = client.scene.add_transform_controls(
            "/fixture_gizmo",
            scale=FIXTURE_GIZMO_SCALE,
            active_axes=(True, True, False),
            disable_sliders=False,
            disable_rotations=False,
            depth_test=False,
            opacity=0.9,
            position=position,
            wxyz=wxyz,
            visible=self.visible,
        )
        giz = _Gizmo(handle, shown=(position, wxyz))
        cid = client.client_id

        @handle.on_update
        async def _(event: viser.TransformControlsEvent) -> None:
            if event.phase == "start":
                giz.dragging = True
            elif event.phase == "end":
                giz.dragging, giz.pending = False, True
                target = event.target
                pos, q = np.array(target.position, float), np.array(target.wxyz, float)
                self._pool.submit(self._release, cid, giz, pos, q)

        with self._lock:
            self._gizmos[cid] = giz

    def detach(self, client_id: int) -> None:
        with self._lock:
            self._gizmos.pop(client_id, None)
        self.last_error.pop(client_id, None)

    # -- the view loop ----------------------------------------------------------------------

    def sync(self, mode: str) -> None:
        """Show the gizmos unless ``mode`` (the snapshot's) is a run or a recording, and
        move every idle one to the live pose."""
        visible = mode not in BUSY_MODES
        mouth, yaw, _ = live_pose(self._st)
        position, wxyz = gizmo_pose(mouth, yaw)
        with self._lock:
            gizmos = list(self._gizmos.values())
        for giz in gizmos:
            if giz.handle.visible != visible:
                giz.handle.visible = visible
            if giz.dragging or giz.pending:
                continue
            if giz.shown is None or not _same(giz.shown, (position, wxyz)):
                giz.shown = (position, wxyz)
                giz.handle.position = position
                giz.handle.wxyz = wxyz
        self.visible = visible

    def stop(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    # -- the worker ---------------------------------------------------------------------------

    def _release(self, cid: int, giz: _Gizmo, position: np.ndarray, wxyz: np.ndarray) -> None:
        try:
            self.move(cid, position, wxyz)
        except Exception as exc:  # noqa: BLE001 - shown to the user like a REST error
            detail = error_detail(exc)
            if studio_fault(exc):
                log.error("jack gizmo move failed", exc_info=exc)
            self.last_error[cid] = detail
            self._notify(cid, "Jack not moved", detail, "red")
        finally:
            giz.pending, giz.shown = False, None  # the view loop puts it at the live pose

    def move(self, cid: int, position: np.ndarray, wxyz: np.ndarray) -> dict[str, Any]:
        """Move the jack where browser ``cid`` released its gizmo (clamped to the range);
        returns the fixture service's reply. Raises what the service raises, or
        :class:`~app.errors.Conflict` when ``cid`` does not hold control."""
        if not self._control.has(cid):
            holder = self._control.holder
            who = holder or "nobody"
            raise Conflict(f"{who} has control: press Take control to move the jack")
        _, _, default_mouth = live_pose(self._st)
        body = FixturePoseIn.model_validate(pose_from_gizmo(position, wxyz, default_mouth))
        out = fixture.set_fixture_pose(self._st, body)
        self.last_error.pop(cid, None)
        self.moves += 1
        return out


def _same(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> bool:
    return bool(np.abs(a[0] - b[0]).max() < _TOL and np.abs(a[1] - b[1]).max() < _TOL)
