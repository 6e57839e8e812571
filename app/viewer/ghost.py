"""The "ghost arm": the arm drawn solid, translucent or not at all.

The learned tube, the demonstrations and the force field run along the plug's
path, which the arm itself occupies; drawn solid, the flange and the hand hide
them. mjviser draws every moving body as batched meshes named
``/bodies/<body>/group<g>``; :class:`GhostArm` creates a frame at
``/bodies/<body>`` for each body of the arm *before* mjviser builds the scene,
so mjviser's meshes become its children and hiding the frame hides them (a
three.js parent's visibility covers its subtree). For "ghost" it adds one
translucent copy per body (``/ghost/<body>``, the same visual geoms, 22 %
opaque, no shadows) and moves the copies with the bodies' poses at the scene's
30 Hz. The arm is every moving body in the kinematic tree of ``root_body``
(the plug's, by default: the links, the hand, the F/T adapter and the plug).

Modes: "solid" (mjviser's meshes), "ghost" (translucent copies), "hidden".
"""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import viser

from app.viewer.overlay_geometry import matrix_to_wxyz

__all__ = ["ARM_MODES", "GHOST_OPACITY", "GhostArm", "arm_bodies"]

#: What the arm can look like.
ARM_MODES = ("solid", "ghost", "hidden")
#: Opacity of the translucent copies.
GHOST_OPACITY = 0.22
_GHOST_COLOR = (150, 165, 185)


def arm_bodies(model: mujoco.MjModel, root_body: str = "plug") -> list[int]:
    """Ids of the moving bodies in the kinematic tree of ``root_body`` (world-welded
    bodies, such as the arm's base, are left out: they never cover the path)."""
    root = int(model.body_rootid[model.body(root_body).id])
    return [
        b
        for b in range(1, model.nbody)
        if int(model.body_rootid[b]) == root and int(model.body_weldid[b]) != 0
    ]


def _visual_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    return [
        g
        for g in range(model.ngeom)
        if int(model.geom_bodyid[g]) == body
        and int(model.geom_group[g]) < 3
        and float(model.geom_rgba[g, 3]) > 0.0
    ]


class GhostArm:
    """The arm's look in a viser scene (thread-safe; see the module doc).

    Create it before mjviser's ``ViserMujocoScene`` on the same server.

    Args:
        server: the studio's viser server.
        model: the live cell's model (read only).
        root_body: a body of the arm (its whole tree is the arm).
    """

    def __init__(
        self, server: viser.ViserServer, model: mujoco.MjModel, root_body: str = "plug"
    ) -> None:
        from mjviser.conversions import get_body_name, merge_geoms

        self.server = server
        self._lock = threading.Lock()
        self.bodies = arm_bodies(model, root_body)
        self.mode = "solid"
        self._frames: list[viser.FrameHandle] = []
        self._copies: list[tuple[int, viser.MeshHandle]] = []
        for b in self.bodies:
            name = get_body_name(model, b)
            self._frames.append(server.scene.add_frame(f"/bodies/{name}", show_axes=False))
            geoms = _visual_geoms(model, b)
            if not geoms:
                continue
            mesh = merge_geoms(model, geoms)
            handle = server.scene.add_mesh_simple(
                f"/ghost/{name}",
                np.asarray(mesh.vertices, np.float32),
                np.asarray(mesh.faces, np.uint32),
                color=_GHOST_COLOR,
                opacity=GHOST_OPACITY,
                cast_shadow=False,
                receive_shadow=False,
                visible=False,
            )
            self._copies.append((b, handle))

    def remove(self) -> None:
        """Take the frames and the copies out of the scene (before the scene is rebuilt
        for another cell; mjviser's meshes under the frames go with them)."""
        with self._lock:
            for frame in self._frames:
                frame.remove()
            for _, handle in self._copies:
                handle.remove()
            self._frames, self._copies = [], []

    def set_mode(self, mode: str, data: mujoco.MjData | None = None) -> None:
        """Show the arm ``mode`` ("solid", "ghost" or "hidden"); ``data`` places the
        copies at once (else at the next :meth:`update`).

        Raises:
            ValueError: an unknown mode.
        """
        if mode not in ARM_MODES:
            raise ValueError(f"unknown arm mode {mode!r}; allowed: {', '.join(ARM_MODES)}")
        with self._lock:
            if mode == self.mode:
                return
            self.mode = mode
            with self.server.atomic():
                if mode == "ghost" and data is not None:
                    self._place(data)
                for frame in self._frames:
                    frame.visible = mode == "solid"
                for _, handle in self._copies:
                    handle.visible = mode == "ghost"

    def update(self, data: mujoco.MjData) -> None:
        """Move the translucent copies to the bodies' poses in ``data`` (only while
        the mode is "ghost"; the scene's thread calls it every frame)."""
        with self._lock:
            if self.mode == "ghost":
                self._place(data)

    def _place(self, data: mujoco.MjData) -> None:
        ids = [b for b, _ in self._copies]
        if not ids:
            return
        wxyz = matrix_to_wxyz(data.xmat[ids].reshape(-1, 3, 3))
        for (b, handle), q in zip(self._copies, wxyz, strict=True):
            handle.position = data.xpos[b]
            handle.wxyz = q
