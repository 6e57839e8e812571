"""A translucent plug that plays the learned reference back, with a time slider (scrub).

:class:`ReferencePreview` owns one shared node, ``/overlays/preview_plug``: the
plug's visual geoms (those within :data:`PLUG_RADIUS` of the TCP site, so the
plug and its latch but not the F/T adapter above), 45 % opaque and amber, in
the TCP site's frame. :meth:`ReferencePreview.scrub` puts it at the reference
position at time ``t`` (linear interpolation of the reference's samples, clamped
to its span), in the plug's orientation at home; :meth:`advance` moves ``t``
on by wall time for the panel's *Animate* checkbox. The node's ``position``
is what the panel prints, so a browser test reads back what was drawn.
Frames and units: base frame, m, s.
"""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import viser

__all__ = ["PLUG_RADIUS", "ReferencePreview", "plug_mesh", "reference_at"]

#: Geoms whose centre lies within this distance of the TCP site are the plug [m].
PLUG_RADIUS = 0.03
_COLOR = (255, 170, 0)
_OPACITY = 0.45
_ROOT = "/overlays/preview_plug"


def reference_at(t: np.ndarray, position: np.ndarray, at: float) -> np.ndarray:
    """The reference position (3,) [m] at time ``at`` [s]: ``position`` (n, 3) [m]
    sampled at ``t`` (n,) [s], increasing, linearly interpolated, clamped to its span."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(position, dtype=float).reshape(-1, 3)
    return np.array([np.interp(at, t, p[:, k]) for k in range(3)])


def plug_mesh(model: mujoco.MjModel, site: int) -> tuple[np.ndarray, np.ndarray]:
    """The plug's visual geoms in the frame of ``site`` (the TCP): vertices (V, 3)
    float32 [m] and faces (F, 3) uint32. Uses the geoms of the site's body and its
    children whose centre is within :data:`PLUG_RADIUS` of the site."""
    from mjviser.conversions import merge_geoms

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = int(model.site_bodyid[site])
    bodies = {body} | {b for b in range(model.nbody) if int(model.body_parentid[b]) == body}
    geoms = [
        g
        for g in range(model.ngeom)
        if int(model.geom_bodyid[g]) in bodies
        and int(model.geom_group[g]) < 3
        and float(model.geom_rgba[g, 3]) > 0.0
        and float(np.linalg.norm(data.geom_xpos[g] - data.site_xpos[site])) < PLUG_RADIUS
    ]
    if not geoms:
        raise ValueError(f"no visual geom within {PLUG_RADIUS * 1e3:g} mm of site {site}")
    verts: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    rot, origin = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
    offset = 0
    for g in geoms:  # each geom in its own body's frame, then into the site's frame
        mesh = merge_geoms(model, [g])
        b = int(model.geom_bodyid[g])
        world = np.asarray(mesh.vertices) @ data.xmat[b].reshape(3, 3).T + data.xpos[b]
        verts.append((world - origin) @ rot)
        faces.append(np.asarray(mesh.faces) + offset)
        offset += len(mesh.vertices)
    return np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32)


class ReferencePreview:
    """The translucent plug along a reference (thread-safe; see the module doc).

    Args:
        server: the studio's viser server.
        mesh: the plug's (vertices, faces) in the TCP frame (:func:`plug_mesh`).
    """

    def __init__(self, server: viser.ViserServer, mesh: tuple[np.ndarray, np.ndarray]) -> None:
        self.server = server
        self._mesh = mesh
        self._lock = threading.Lock()
        self._node: viser.MeshHandle | None = None
        self._t = np.zeros(1)
        self._p = np.zeros((1, 3))
        #: The time shown [s] and whether *Animate* is on.
        self.at = 0.0
        self.playing = False
        self._clock = 0.0

    @property
    def shown(self) -> bool:
        return self._node is not None

    @property
    def duration(self) -> float:
        """The reference's span [s] (0 when none is shown)."""
        return float(self._t[-1] - self._t[0]) if self.shown else 0.0

    @property
    def position(self) -> np.ndarray | None:
        """Where the node is drawn (3,) [m] (the scene node's own position), or None."""
        node = self._node
        return None if node is None else np.asarray(node.position, dtype=float)

    def shown_at(self) -> tuple[float, float, np.ndarray] | None:
        """The time shown [s], the reference's span [s] and where the node is drawn (3,)
        [m], read together (a scrub moves the time and the node under the same lock), or
        None when no reference is shown."""
        with self._lock:
            node = self._node
            if node is None:
                return None
            return self.at, self.duration, np.asarray(node.position, dtype=float)

    def show(self, t: np.ndarray, position: np.ndarray, wxyz: np.ndarray) -> None:
        """Show the plug at the start of the reference ``position`` (n, 3) [m] sampled at
        ``t`` (n,) [s], oriented ``wxyz`` (4,) (the TCP's orientation)."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("the reference needs at least 2 samples at increasing times")
        verts, faces = self._mesh
        with self._lock:
            self._t = t - t[0]
            self._p = np.asarray(position, dtype=float).reshape(-1, 3)
            self.at, self.playing = 0.0, False
            self._node = self.server.scene.add_mesh_simple(
                _ROOT,
                verts,
                faces,
                color=_COLOR,
                opacity=_OPACITY,
                cast_shadow=False,
                receive_shadow=False,
                wxyz=np.asarray(wxyz, dtype=float),
                position=self._p[0],
            )

    def scrub(self, at: float) -> np.ndarray | None:
        """Move the plug to the reference at ``at`` [s] (clamped to its span); returns
        the node's new position (3,) [m], None when no reference is shown."""
        with self._lock:
            node = self._node
            if node is None:
                return None
            self.at = float(np.clip(at, 0.0, self._t[-1]))
            if not self.playing:
                self._clock = self.at
            node.position = reference_at(self._t, self._p, self.at)
            return np.asarray(node.position, dtype=float)

    def play(self, on: bool) -> None:
        """Start (from the time shown) or stop the animation."""
        self._clock = self.at
        self.playing = bool(on) and self.shown

    def advance(self, dt: float) -> bool:
        """While playing, move ``dt`` [s] on (back to the start after the end); returns
        whether it moved."""
        if not self.playing or not self.shown:
            return False
        end = float(self._t[-1])
        clock = self._clock + dt
        self._clock = clock if clock <= end + 0.5 else 0.0  # rests 0.5 s at the end
        self.scrub(min(self._clock, end))
        return True

    def hide(self) -> None:
        with self._lock:
            node, self._node = self._node, None
            self.playing = False
        if node is not None:
            node.remove()
