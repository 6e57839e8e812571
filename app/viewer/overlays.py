"""The studio's own 3-D overlays, drawn with viser's API beside mjviser's cell.

:class:`Overlays` owns every shared (all-browsers) overlay node under
``/overlays``: the live force arrow beside the TCP and the virtual-spring line
from the TCP to the haptic target (updated from snapshots, at most at the
view loop's 30 Hz and only when they changed), and the learned and recorded
data on demand: the covariance tube (one batched-mesh node of ellipsoids),
the reference centre line, the expected-force arrows along it, the
demonstration lines (one line-segments node, one colour per demonstration)
and the force-field arrows. Many samples are always one batched node, never
one node per sample. Frames and units: base frame, m, N.

:attr:`Overlays.counts` says what is shown (the GUI prints it, the browser
tests read it).
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from app.viewer.overlay_geometry import (
    LEVEL_COLORS,
    arrow_points,
    decimate,
    ellipsoid_poses,
    polyline_segments,
    unit_sphere,
)
from sim.feedback import LEVELS, ForceFeedback, force_levels

__all__ = ["FORCE_M_PER_N", "TUBE_MAX", "Overlays"]

#: Length of the live force arrow per newton [m/N], and its cap [m].
FORCE_M_PER_N = 0.004
FORCE_MAX_M = 0.08
#: Below this magnitude the live force arrow is hidden [N].
FORCE_HIDE_N = 0.1
#: Most ellipsoids in the tube, and most expected-force arrows along the reference.
TUBE_MAX = 150
EXPECTED_MAX = 30
#: Tube semi-axes in standard deviations.
TUBE_SIGMAS = 2.0
_ROOT = "/overlays"
_SPRING_COLOR = (200, 60, 200)
_CONNECTOR_COLOR = (120, 120, 120)
_TUBE_COLOR = (40, 120, 230)
_EXPECTED_COLOR = (255, 140, 0)


class Overlays:
    """The shared overlay nodes of one viser server (thread-safe; see the module doc).

    Args:
        server: the studio's viser server.
        force_offset: (3,) where the live force arrow starts relative to the TCP [m].
            The plug is small and sits between the F/T adapter above and the jack
            below, which would hide an arrow drawn from the tip (viser's arrows are
            depth-tested), so the arrow is drawn beside it, in front of the default
            view, with a thin grey line joining it to the TCP. Zero: at the TCP.
    """

    def __init__(self, server: viser.ViserServer, force_offset: np.ndarray | None = None) -> None:
        self.server = server
        self._lock = threading.Lock()
        self._offset = np.zeros(3) if force_offset is None else np.asarray(force_offset, float)
        scene = server.scene
        self._force = scene.add_arrows(
            f"{_ROOT}/force",
            points=np.zeros((1, 2, 3), np.float32),
            colors=LEVEL_COLORS["ok"],
            shaft_radius=0.0015,
            head_radius=0.004,
            head_length=0.008,
            visible=False,
        )
        # Two segments: the spring (TCP -> haptic target) and the arrow's connector.
        self._lines = scene.add_line_segments(
            f"{_ROOT}/spring",
            points=np.zeros((2, 2, 3), np.float32),
            colors=np.array([[_SPRING_COLOR] * 2, [_CONNECTOR_COLOR] * 2], np.uint8),
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )
        self._last: tuple[np.ndarray, np.ndarray, str] | None = None
        self._sphere = unit_sphere()
        self._nodes: dict[str, object] = {}
        #: What is drawn: name -> number of primitives (ellipsoids, arrows, lines).
        self.counts: dict[str, int] = {}
        #: Live feedback frames actually sent (changed since the previous one).
        self.feedback_frames = 0
        self.force_text = "force arrow: hidden (< 0.1 N)"

    # -- live feedback ------------------------------------------------------------------

    def update_feedback(self, tcp: np.ndarray, target: np.ndarray, fb: ForceFeedback) -> None:
        """Force arrow along ``fb.force`` (4 mm per N, at most 80 mm), coloured by
        ``fb.level``, from ``tcp`` (3,) [m] plus the offset; the spring line from
        ``tcp`` to the haptic ``target`` (3,) [m]. Sends nothing when both moved less
        than 0.1 mm and the level is unchanged."""
        tcp = np.asarray(tcp, float)
        tail = tcp + self._offset
        arrow = arrow_points(tail, fb.force, m_per_unit=FORCE_M_PER_N, max_length=FORCE_MAX_M)[0]
        spring = np.stack([tcp, np.asarray(target, float)])
        last = self._last
        if (
            last is not None
            and last[2] == fb.level
            and np.abs(arrow - last[0]).max() < 1e-4
            and np.abs(spring - last[1]).max() < 1e-4
        ):
            return
        self._last = (arrow, spring, fb.level)
        shown = fb.magnitude >= FORCE_HIDE_N
        self.force_text = (
            f"force arrow: {fb.magnitude:.1f} N {fb.level}"
            if shown
            else "force arrow: hidden (< 0.1 N)"
        )
        stretched = bool(np.linalg.norm(spring[1] - spring[0]) >= 2e-4)
        lines = np.stack(
            [spring if stretched else spring[[0, 0]], np.stack([tcp, tail if shown else tcp])]
        )
        with self.server.atomic():
            self._force.points = arrow[None].astype(np.float32)
            self._force.colors = np.array(LEVEL_COLORS[fb.level], np.uint8)
            self._force.visible = shown
            self._lines.points = lines.astype(np.float32)
            self._lines.visible = stretched or (shown and bool(np.any(self._offset)))
        self.feedback_frames += 1

    # -- learned reference ----------------------------------------------------------------

    def show_reference(self, position: np.ndarray, cov: np.ndarray, force: np.ndarray) -> None:
        """The covariance tube, centre line and expected-force arrows of a reference.

        Args:
            position: (n, 3) reference TCP positions [m].
            cov: (n, 3, 3) their covariances [m^2]; the tube shows 2-sigma ellipsoids.
            force: (n, 3) expected contact force on the plug [N].
        """
        idx = decimate(position.shape[0], TUBE_MAX)
        wxyz, scales = ellipsoid_poses(cov[idx], sigmas=TUBE_SIGMAS)
        verts, faces = self._sphere
        line, line_colors = polyline_segments(
            [position], colors=np.array([_TUBE_COLOR], np.uint8), at_most=400
        )
        ex = decimate(position.shape[0], EXPECTED_MAX)
        arrows = arrow_points(position[ex], force[ex], m_per_unit=0.002, max_length=0.03)
        keep = np.linalg.norm(arrows[:, 1] - arrows[:, 0], axis=1) >= 2e-4
        scene = self.server.scene
        with self._lock, self.server.atomic():
            self._put(
                "tube",
                scene.add_batched_meshes_simple(
                    f"{_ROOT}/tube",
                    verts,
                    faces,
                    batched_wxyzs=wxyz,
                    batched_positions=position[idx],
                    batched_scales=scales,
                    batched_colors=_TUBE_COLOR,
                    opacity=0.3,
                    cast_shadow=False,
                    receive_shadow=False,
                    lod="off",
                ),
                len(idx),
            )
            self._put(
                "reference",
                scene.add_line_segments(
                    f"{_ROOT}/reference", line, line_colors, thickness=2.0, thickness_units="screen"
                ),
                1,
            )
            self._put(
                "expected_force",
                scene.add_arrows(
                    f"{_ROOT}/expected_force",
                    points=arrows[keep].astype(np.float32) if keep.any() else arrows[:1],
                    colors=_EXPECTED_COLOR,
                    shaft_radius=0.0006,
                    head_radius=0.0015,
                    head_length=0.003,
                    visible=bool(keep.any()),
                ),
                int(keep.sum()),
            )

    # -- demonstrations and the force field -------------------------------------------------

    def show_demos(self, paths: list[np.ndarray]) -> None:
        """Polylines (each (n_i, 3) [m]), one colour each, as one line-segments node."""
        points, colors = polyline_segments(paths)
        with self._lock:
            if points.shape[0] == 0:
                self._drop("demos")
                return
            node = self.server.scene.add_line_segments(
                f"{_ROOT}/demos", points, colors, thickness=2.0, thickness_units="screen"
            )
            self._put("demos", node, len(paths))

    def show_field(self, points: np.ndarray, vectors: np.ndarray) -> None:
        """Field arrows from ``points`` (n, 3) [m] along ``vectors`` (n, 3) [N], coloured
        by severity level (green / amber / red), 0.4 mm per N, at most 6 mm long."""
        arrows = arrow_points(points, vectors, m_per_unit=4e-4, max_length=0.006)
        levels = force_levels(vectors)
        colors = np.array([LEVEL_COLORS[LEVELS[i]] for i in levels], np.uint8)
        with self._lock:
            node = self.server.scene.add_arrows(
                f"{_ROOT}/field",
                points=arrows.astype(np.float32),
                colors=colors,
                shaft_radius=0.0003,
                head_radius=0.0008,
                head_length=0.0015,
            )
            self._put("field", node, len(points))

    def hide(self, *names: str) -> None:
        """Remove the named on-demand overlays ("tube", "reference", "expected_force",
        "demos", "field"); unknown or absent names are ignored."""
        with self._lock:
            for name in names:
                self._drop(name)

    def describe(self) -> str:
        """One line saying what is drawn, e.g. ``force arrow: 2.1 N ok · tube: 150
        ellipsoids · field: 81 arrows``."""
        units = {
            "tube": "ellipsoids",
            "expected_force": "arrows",
            "demos": "lines",
            "field": "arrows",
        }
        parts = [f"{k}: {n} {u}" for k, u in units.items() if (n := self.counts.get(k)) is not None]
        return " · ".join([self.force_text, *parts])

    # -- internals -----------------------------------------------------------------

    def _put(self, name: str, node: object, count: int) -> None:
        # Adding a node under an existing name replaces it in viser: keep the new handle.
        self._nodes[name] = node
        self.counts[name] = count

    def _drop(self, name: str) -> None:
        node = self._nodes.pop(name, None)
        self.counts.pop(name, None)
        remove = getattr(node, "remove", None)
        if remove is not None:
            remove()
