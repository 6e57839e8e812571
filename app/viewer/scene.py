"""The studio's 3-D view: the live cell in viser (a view only, fed from the simulation thread).

:class:`StudioScene` builds the cell's geometry once with mjviser's
``ViserMujocoScene`` (camera tracking off: the cell is fixed in the room) and
sets a starting camera that looks at the jack. The simulation thread calls
:meth:`StudioScene.offer` at 30 Hz, which only copies the body poses (a few
microseconds); the scene's own thread then pushes the newest poses with
``update_from_mjdata`` from its private ``MjData`` copy (superseded frames are
dropped, never queued). ``update_time`` measures that push per frame in CPU
time (the work, which holds the GIL), ``update_wall`` in wall time.
Only the visual geoms are shown (mjviser hides geom groups 3-5, where the
arm's collision meshes live; the sites are hidden too); ``lite`` turns off
shadows and the environment map for software WebGL. The studio's own
overlays, the haptic gizmo and the panel are added beside it by :mod:`app.viewer.view`.
"""

from __future__ import annotations

import logging
import threading
import time

import mujoco
import numpy as np
import viser

from app.live import Timings

log = logging.getLogger("lfd_studio.scene")

__all__ = [
    "CAMERA_DIRECTION",
    "CAMERA_DISTANCE",
    "CAMERA_FOV_DEG",
    "StudioScene",
    "camera_pose",
    "start_viser",
]


#: Starting camera: distance from the point it looks at [m], direction from that point
#: (base frame, unnormalised), vertical FOV. In front of the jack on the latch's (+y) side
#: and only ~13 degrees above the plug: from higher up, the hand (16 cm wide, its
#: underside just above the plug's boot) hides the plug.
CAMERA_DISTANCE = 0.25
CAMERA_DIRECTION = (0.75, 0.45, 0.2)
CAMERA_FOV_DEG = 50.0
#: The camera looks this far above the jack's mouth [m] (between the mouth and the
#: plug at its home pose 60 mm above it).
CAMERA_LIFT = 0.03


def camera_pose(focus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starting camera for a jack mouth at ``focus`` (3,) [m]: (look_at, position), each
    (3,) [m] in the base frame, framing the plug and the jack ~0.25 m away."""
    look_at = np.asarray(focus, dtype=float) + np.array([0.0, 0.0, CAMERA_LIFT])
    direction = np.asarray(CAMERA_DIRECTION, dtype=float)
    return look_at, look_at + CAMERA_DISTANCE * direction / np.linalg.norm(direction)


def start_viser(host: str, port: int) -> viser.ViserServer:
    """A viser server on ``host:port`` (``port`` 0: any free port; a taken port makes
    viser move to the next free one, so read the real one with ``get_port()``)."""
    return viser.ViserServer(host=host, port=port, label="LfD Studio", verbose=False)


class StudioScene:
    """The live cell in a viser server.

    Args:
        server: the viser server (created and stopped by the studio's lifespan).
        model: the live cell's ``MjModel`` (read only).
        focus: (3,) point the starting camera looks at (the jack's mouth) [m].
        lite: light rendering for software WebGL: no shadows, no environment map.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        model: mujoco.MjModel,
        *,
        focus: np.ndarray | None = None,
        lite: bool = False,
    ) -> None:
        from mjviser import ViserMujocoScene

        self.server = server
        self._scene = ViserMujocoScene(server, model, num_envs=1)
        self._scene.camera_tracking_enabled = False
        self._scene.site_groups_visible = [False] * 6  # sites are markers, not parts
        self._scene.rebuild_visual_handles()
        if lite:
            server.scene.configure_environment_map(None)
            server.scene.configure_default_lights(True, cast_shadow=False)
        look_at, position = camera_pose(np.zeros(3) if focus is None else focus)
        server.initial_camera.fov = np.deg2rad(CAMERA_FOV_DEG)
        server.initial_camera.look_at = look_at
        server.initial_camera.position = position
        self._data = mujoco.MjData(model)  # this thread's copy, the one mjviser reads
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self._cond = threading.Condition()
        self._stopping = False
        self.frames = 0
        self.dropped = 0
        self.update_time = Timings()  # CPU time of one frame's push (this thread's own work)
        self.update_wall = Timings()  # wall time of the same, waits for the GIL included
        self._thread = threading.Thread(target=self._loop, name="lfd-scene", daemon=True)
        self._thread.start()

    def offer(self, data: mujoco.MjData) -> None:
        """Copy the body poses of ``data`` for the next frame (called by the simulation
        thread; a frame not pushed yet is replaced)."""
        frame = (data.xpos.copy(), data.xmat.copy(), data.qpos.copy(), float(data.time))
        with self._cond:
            if self._pending is not None:
                self.dropped += 1
            self._pending = frame
            self._cond.notify()

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                xpos, xmat, qpos, t = self._pending  # type: ignore[misc]
                self._pending = None
            d = self._data
            d.xpos[:], d.xmat[:], d.qpos[:], d.time = xpos, xmat, qpos, t
            t0, c0 = time.perf_counter(), time.thread_time()
            try:
                self._scene.update_from_mjdata(d)
            except Exception:  # noqa: BLE001 - a view problem must not end the view
                log.exception("scene update failed")
            self.update_time.add(time.thread_time() - c0)
            self.update_wall.add(time.perf_counter() - t0)
            self.frames += 1

    def stop(self) -> None:
        """Stop the push thread (the viser server is stopped by its owner)."""
        with self._cond:
            self._stopping = True
            self._cond.notify()
        self._thread.join(5.0)

    @property
    def port(self) -> int:
        return int(self.server.get_port())
