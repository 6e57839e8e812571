"""The studio's 3-D view: the live cell in viser (a view only, fed from the simulation thread).

:class:`StudioScene` builds the cell's geometry once with mjviser's
``ViserMujocoScene`` (camera tracking off: the cell is fixed in the room) and
sets the starting camera to the overview preset (:mod:`app.viewer.camera`: the
arm, the jack and the taught path at once). The arm can be drawn solid,
translucent or not at all (:class:`~app.viewer.ghost.GhostArm`, set with
:meth:`StudioScene.set_arm`; applied and moved by the scene's thread). The simulation thread calls
:meth:`StudioScene.offer` at 30 Hz, which only copies the body poses (a few
microseconds); the scene's own thread then pushes the newest poses with
``update_from_mjdata`` from its private ``MjData`` copy (superseded frames are
dropped, never queued). ``update_time`` measures that push per frame in CPU
time (the work, which holds the GIL), ``update_wall`` in wall time.
Only the visual geoms are shown (mjviser hides geom groups 3-5, where the
arm's collision meshes live; the sites are hidden too); ``lite`` turns off
shadows and the environment map for software WebGL, draws the moving bodies at
mjviser's reduced level of detail (about 1000 vertices a mesh) from any distance
instead of beyond 2 m, and leaves out the fixed bodies' shadow-catching twins
(:func:`_lite_meshes`): software WebGL had spent 0.3-0.45 s of CPU on each frame of
the overview. The studio's own
overlays, the haptic gizmo and the panel are added beside it by :mod:`app.viewer.view`.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np
import viser

from app.live import Timings
from app.viewer.camera import (
    CAMERA_DIRECTION,
    CAMERA_DISTANCE,
    CAMERA_FOV_DEG,
    camera_pose,
    preset,
)
from app.viewer.ghost import ARM_MODES, GhostArm

log = logging.getLogger("lfd_studio.scene")

__all__ = [
    "CAMERA_DIRECTION",
    "CAMERA_DISTANCE",
    "CAMERA_FOV_DEG",
    "StudioScene",
    "camera_pose",
    "start_viser",
]


def start_viser(host: str, port: int) -> viser.ViserServer:
    """A viser server on ``host:port`` (``port`` 0: any free port; a taken port makes
    viser move to the next free one, so read the real one with ``get_port()``)."""
    return viser.ViserServer(host=host, port=port, label="LfD Studio", verbose=False)


#: A frame whose bodies all lie within this of the last pushed poses (metres, and
#: rotation-matrix entries) is not pushed: an arm at rest sends nothing, and an idle
#: browser draws nothing.
STILL_TOL = 1e-6

#: Camera distance [m] from which a lite view draws the reduced meshes (any real view).
LITE_LOD_DISTANCE = 0.05


@contextlib.contextmanager
def _lite_meshes(server: viser.ViserServer) -> Iterator[None]:
    """While open, the meshes mjviser adds are cheap for software WebGL: a batched mesh
    with a reduced level of detail uses it from :data:`LITE_LOD_DISTANCE` on (mjviser
    switches at 2 m), and a fixed mesh gets no shadow-catching twin (viser draws one,
    blended over the whole mesh, for a fractional ``receive_shadow``; lite casts none)."""
    scene = server.scene
    add_batched, add_mesh = scene.add_batched_meshes_trimesh, scene.add_mesh_trimesh

    def batched(*args: Any, lod: Any = "auto", **kwargs: Any) -> Any:
        if isinstance(lod, tuple):
            lod = tuple((LITE_LOD_DISTANCE, ratio) for _, ratio in lod)
        return add_batched(*args, lod=lod, **kwargs)

    def mesh(*args: Any, **kwargs: Any) -> Any:
        return add_mesh(*args, **{**kwargs, "receive_shadow": False})

    scene.add_batched_meshes_trimesh = batched  # type: ignore[method-assign]
    scene.add_mesh_trimesh = mesh  # type: ignore[method-assign]
    try:
        yield
    finally:
        del scene.add_batched_meshes_trimesh, scene.add_mesh_trimesh  # the class's again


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
        self.server = server
        self.lite = lite
        #: Held while the scene's thread pushes a frame and while :meth:`rebuild` swaps
        #: the model, so a frame is never drawn with another cell's model.
        self._build_lock = threading.RLock()
        self._build(model)
        self._arm = self.ghost.mode
        if lite:
            server.scene.configure_environment_map(None)
            server.scene.configure_default_lights(True, cast_shadow=False)
        self.refocus(np.zeros(3) if focus is None else focus)
        self.rebuilds = 0  # times the scene was rebuilt for another cell (:meth:`rebuild`)
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self._cond = threading.Condition()
        self._stopping = False
        self.frames = 0
        self.dropped = 0
        self.still = 0  # frames not pushed: no body had moved (:data:`STILL_TOL`)
        self._shown: tuple[np.ndarray, np.ndarray] | None = None  # poses pushed last
        self.update_time = Timings()  # CPU time of one frame's push (this thread's own work)
        self.update_wall = Timings()  # wall time of the same, waits for the GIL included
        self._thread = threading.Thread(target=self._loop, name="lfd-scene", daemon=True)
        self._thread.start()

    def _build(self, model: mujoco.MjModel) -> None:
        from mjviser import ViserMujocoScene

        server = self.server
        self.ghost = GhostArm(server, model)  # before mjviser: its frames parent the arm
        with _lite_meshes(server) if self.lite else contextlib.nullcontext():
            self._scene = ViserMujocoScene(server, model, num_envs=1)
            self._scene.camera_tracking_enabled = False
            self._scene.site_groups_visible = [False] * 6  # sites are markers, not parts
            # hide the site handles; mjviser's rebuild_visual_handles would also build every
            # mesh a second time (0.3 s of a studio's start)
            hide = getattr(self._scene, "_sync_visibilities", None)
            (hide or self._scene.rebuild_visual_handles)()
        self.model = model
        self._data = mujoco.MjData(model)  # this thread's copy, the one mjviser reads

    def rebuild(self, model: mujoco.MjModel, focus: np.ndarray) -> None:
        """Show another cell (the live cell was rebuilt for another task): the old cell's
        meshes leave the scene, ``model``'s are built (mjviser's ``ViserMujocoScene``
        anew), the arm keeps its look, and new browsers start at the overview of the
        mouth at ``focus`` (3,) [m]. A pending frame of the old cell is dropped; call it
        from the thread that offers frames (the simulation thread), between offers."""
        with self._build_lock:
            with self._cond:
                self._pending = None
            self._remove()
            with self.server.atomic():
                self._build(model)
            self.ghost.set_mode(self._arm, self._data)
            self._shown = None
            self.rebuilds += 1
        self.refocus(focus)

    def _remove(self) -> None:
        """Take every node mjviser and the ghost added for the current model out of the
        scene. mjviser has no public teardown: its handles are removed as its own
        ``rebuild_visual_handles`` removes them."""
        old = self._scene
        handles: list[Any] = [g.handle for g in getattr(old, "_mesh_groups", [])]
        for attr in ("_fixed_geom_handles", "_fixed_site_handles", "site_handles_by_group"):
            handles.extend(getattr(old, attr, {}).values())
        handles.extend(getattr(old, "_decor_handles", {}).values())
        handles.extend(getattr(old, "_hull_fixed_handles", {}).values())
        handles.extend(h for h, _ in getattr(old, "_hull_dynamic_handles", []))
        for handle in handles:
            handle.remove()
        old.fixed_bodies_frame.remove()
        self.ghost.remove()

    def refocus(self, focus: np.ndarray) -> None:
        """Start new browsers at the overview of a jack whose mouth is at ``focus`` (3,)
        [m] (browsers already connected keep their camera)."""
        self.focus = np.asarray(focus, dtype=float).copy()
        start = preset("overview", self.focus)
        cam = self.server.initial_camera
        cam.fov = np.deg2rad(start.fov_deg)
        cam.look_at = start.look_at
        cam.position = start.position
        cam.up = start.up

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
            with self._build_lock:
                self._push(xpos, xmat, qpos, t)

    def _push(self, xpos: np.ndarray, xmat: np.ndarray, qpos: np.ndarray, t: float) -> None:
        """Draw one frame (the scene's thread, under the build lock)."""
        d = self._data
        if d.xpos.shape != xpos.shape or d.qpos.shape != qpos.shape:
            return  # a frame of a cell no longer shown
        d.xpos[:], d.xmat[:], d.qpos[:], d.time = xpos, xmat, qpos, t
        self.frames += 1
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            self.ghost.set_mode(self._arm, d)
            if not self._moved(xpos, xmat):
                self.still += 1
                return
            self._scene.update_from_mjdata(d)
            self.ghost.update(d)
        except Exception:  # noqa: BLE001 - a view problem must not end the view
            log.exception("scene update failed")
        self._shown = (xpos, xmat)
        self.update_time.add(time.thread_time() - c0)
        self.update_wall.add(time.perf_counter() - t0)

    def _moved(self, xpos: np.ndarray, xmat: np.ndarray) -> bool:
        """Whether a body moved by more than :data:`STILL_TOL` since the last push."""
        if self._shown is None:
            return True
        shown_pos, shown_mat = self._shown
        return bool(
            np.abs(xpos - shown_pos).max() > STILL_TOL or np.abs(xmat - shown_mat).max() > STILL_TOL
        )

    def set_arm(self, mode: str) -> None:
        """Draw the arm ``mode``: "solid", "ghost" (translucent) or "hidden" (from the
        next frame, at most 1/30 s later).

        Raises:
            ValueError: an unknown mode.
        """
        if mode not in ARM_MODES:
            raise ValueError(f"unknown arm mode {mode!r}; allowed: {', '.join(ARM_MODES)}")
        self._arm = mode

    @property
    def arm(self) -> str:
        """The arm's look requested last (:meth:`set_arm`)."""
        return self._arm

    def stop(self) -> None:
        """Stop the push thread (the viser server is stopped by its owner)."""
        with self._cond:
            self._stopping = True
            self._cond.notify()
        self._thread.join(5.0)

    @property
    def port(self) -> int:
        return int(self.server.get_port())
