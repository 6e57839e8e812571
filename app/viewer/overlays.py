"""The studio's own 3-D overlays, drawn with viser's API beside mjviser's cell.

:class:`Overlays` owns every shared (all-browsers) overlay node under
``/overlays``: the live force arrow beside the TCP and the virtual-spring line
from the TCP to the haptic target (updated from snapshots, at most at the
view loop's 30 Hz and only when they changed), and the learned and recorded
data on demand: the covariance tube (one batched-mesh node of ellipsoids),
the reference centre line, the expected-force arrows along it, the
demonstration lines (one line-segments node, one colour per demonstration, a
label with its id at its middle) and the force-field arrows. The tube's
ellipsoids are coloured by the expected force's magnitude on
:data:`~app.viewer.overlay_geometry.FORCE_RAMP`; :meth:`Overlays.legend_html`
is the panel's key to those colours. Many samples are always one batched node, never
one node per sample. Frames and units: base frame, m, N.

:attr:`Overlays.counts` says what is shown (the GUI prints it, the browser
tests read it).
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from app.viewer.overlay_geometry import (
    DEMO_PALETTE,
    FORCE_RAMP,
    LEVEL_COLORS,
    arrow_points,
    decimate,
    ellipsoid_poses,
    force_colors,
    hex_color,
    polyline_segments,
    unit_sphere,
)
from sim.teaching.feedback import LEVELS, ForceFeedback, force_levels

__all__ = ["FORCE_M_PER_N", "PATH_OVERLAYS", "TUBE_MAX", "Overlays"]

#: Length of the live force arrow per newton [m/N], and its cap [m].
FORCE_M_PER_N = 0.004
FORCE_MAX_M = 0.08
#: Below this magnitude the live force arrow is hidden [N].
FORCE_HIDE_N = 0.1
#: Most ellipsoids in the tube, and most expected-force arrows along the reference.
TUBE_MAX = 150
EXPECTED_MAX = 30
#: Tube semi-axes in standard deviations, and its opacity.
TUBE_SIGMAS = 2.0
TUBE_OPACITY = 0.5
#: The overlays that run along the plug's path (the arm hides them when solid).
PATH_OVERLAYS = ("tube", "demos", "field")
_ROOT = "/overlays"
_SPRING_COLOR = (200, 60, 200)
_CONNECTOR_COLOR = (120, 120, 120)
_LINE_COLOR = (50, 50, 60)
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
        #: The tube ramp's top [N] and the ids of the demonstrations drawn (legend).
        self.force_top = 0.0
        self.demo_ids: list[int] = []
        #: Increases whenever what is drawn changes (the panels redraw their legend).
        self.version = 0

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

        The ellipsoids are coloured by the expected force's magnitude, from 0 N (blue)
        to the reference's largest (red).

        Args:
            position: (n, 3) reference TCP positions [m].
            cov: (n, 3, 3) their covariances [m^2]; the tube shows 2-sigma ellipsoids.
            force: (n, 3) expected contact force on the plug [N].
        """
        idx = decimate(position.shape[0], TUBE_MAX)
        wxyz, scales = ellipsoid_poses(cov[idx], sigmas=TUBE_SIGMAS)
        verts, faces = self._sphere
        line, line_colors = polyline_segments(
            [position], colors=np.array([_LINE_COLOR], np.uint8), at_most=400
        )
        ex = decimate(position.shape[0], EXPECTED_MAX)
        arrows = arrow_points(position[ex], force[ex], m_per_unit=0.002, max_length=0.03)
        keep = np.linalg.norm(arrows[:, 1] - arrows[:, 0], axis=1) >= 2e-4
        magnitude = np.linalg.norm(np.asarray(force, float).reshape(-1, 3), axis=1)
        top = max(1.0, float(np.ceil(magnitude.max()))) if magnitude.size else 1.0
        colors = force_colors(magnitude[idx], top)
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
                    batched_colors=colors,
                    opacity=TUBE_OPACITY,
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
            self.force_top = top

    # -- demonstrations and the force field -------------------------------------------------

    def show_demos(self, paths: list[np.ndarray], ids: list[int] | None = None) -> None:
        """Polylines (each (n_i, 3) [m]), one colour each (:data:`DEMO_PALETTE`, in
        order), as one line-segments node; each labelled "demo <id>" at its middle
        (``ids``: one per path, default 1, 2, ...)."""
        ids = list(range(1, len(paths) + 1)) if ids is None else [int(i) for i in ids]
        if len(ids) != len(paths):
            raise ValueError(f"{len(paths)} paths but {len(ids)} ids")
        points, colors = polyline_segments(paths)
        scene = self.server.scene
        with self._lock, self.server.atomic():
            self._drop("demo_labels")
            if points.shape[0] == 0:
                self._drop("demos")
                self.demo_ids = []
                return
            node = scene.add_line_segments(
                f"{_ROOT}/demos", points, colors, thickness=2.5, thickness_units="screen"
            )
            self._put("demos", node, len(paths))
            labels = scene.add_frame(f"{_ROOT}/demo_labels", show_axes=False)
            for k, (path, demo_id) in enumerate(zip(paths, ids, strict=True)):
                p = np.asarray(path, float).reshape(-1, 3)
                if p.shape[0] == 0:
                    continue
                scene.add_label(
                    f"{_ROOT}/demo_labels/demo_{demo_id}",
                    f"demo {demo_id}",
                    position=p[(p.shape[0] * (k + 1)) // (len(paths) + 1)],
                    font_screen_scale=0.8,
                )
            self._nodes["demo_labels"] = labels
            self.demo_ids = ids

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
                if name == "demos":
                    self._drop("demo_labels")
                    self.demo_ids = []

    @property
    def along_path(self) -> bool:
        """Whether an overlay along the plug's path is drawn (tube, demos, field)."""
        return any(name in self.counts for name in PATH_OVERLAYS)

    def legend_html(self) -> str:
        """The key to the colours drawn (HTML for the panel): the tube's force ramp
        with its range, each demonstration's colour and id, the field's levels."""
        rows: list[str] = []
        if "tube" in self.counts:
            stops = ", ".join(hex_color(c) for c in FORCE_RAMP)
            rows.append(
                "<div>tube: expected |F| "
                f'<span style="display:inline-block;width:90px;height:9px;'
                f'vertical-align:middle;background:linear-gradient(90deg,{stops})"></span>'
                f" 0 – {self.force_top:g} N</div>"
            )
        if self.demo_ids:
            chips = " ".join(
                f'<span style="color:{hex_color(DEMO_PALETTE[k % len(DEMO_PALETTE)])}">■ {i}</span>'
                for k, i in enumerate(self.demo_ids)
            )
            rows.append(f"<div>demos: {chips}</div>")
        if "field" in self.counts:
            chips = " ".join(
                f'<span style="color:{hex_color(c)}">■ {name}</span>'
                for name, c in LEVEL_COLORS.items()
            )
            rows.append(f"<div>field: {chips}</div>")
        if not rows:
            return '<div style="font-size:12px;opacity:.7">legend: nothing drawn</div>'
        return '<div style="font-size:12px;line-height:1.6">' + "".join(rows) + "</div>"

    def describe(self) -> str:
        """One line saying what is drawn, e.g. ``force arrow: 2.1 N ok · tube: 150
        ellipsoids ending at (500.0, 0.0, 85.3) mm · field: 81 arrows``."""
        units = {
            "tube": "ellipsoids",
            "expected_force": "arrows",
            "demos": "lines",
            "field": "arrows",
        }
        parts = [f"{k}: {n} {u}" for k, u in units.items() if (n := self.counts.get(k)) is not None]
        end = self.tube_end()
        if end is not None and parts:  # where the tube ends: in the jack it was drawn for
            x, y, z = (end * 1e3).round(1)
            parts[0] += f" ending at ({x:.1f}, {y:.1f}, {z:.1f}) mm"
        return " · ".join([self.force_text, *parts])

    def tube_end(self) -> np.ndarray | None:
        """(3,) the centre of the tube's last ellipsoid as its scene node holds it [m]
        (the reference's end: the plug seated in the jack), or None with no tube."""
        node = self._nodes.get("tube")
        positions = getattr(node, "batched_positions", None)
        if positions is None or len(positions) == 0:
            return None
        return np.asarray(positions[-1], dtype=float).copy()

    # -- internals -----------------------------------------------------------------

    def _put(self, name: str, node: object, count: int) -> None:
        # Adding a node under an existing name replaces it in viser: keep the new handle.
        self._nodes[name] = node
        self.counts[name] = count
        self.version += 1

    def _drop(self, name: str) -> None:
        node = self._nodes.pop(name, None)
        if self.counts.pop(name, None) is not None:
            self.version += 1
        remove = getattr(node, "remove", None)
        if remove is not None:
            remove()
