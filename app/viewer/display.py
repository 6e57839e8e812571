"""How the view looks: the cameras of each browser, the arm's look, the reference preview.

:class:`Display` is shared by every panel (one per studio):

* the camera presets (:mod:`app.viewer.camera`) are per browser: a preset moves
  that browser's camera only, and "follow" keeps it on the plug (the view loop
  calls :meth:`Display.follow` every frame for browsers following it);
* the arm's look is shared (the scene is): "auto" (the default) shows it
  translucent while the tube, the demonstrations or the force field are drawn
  or the preview plug is shown, solid otherwise; "solid", "ghost" and "hidden"
  force a look (:meth:`Display.sync` applies it, from the view loop);
* the preview plug (:class:`~app.viewer.preview.ReferencePreview`) moves along
  the shown reference with the panel's time slider.

:func:`is_embedded` tells a browser that the studio page embeds (its viser
websocket connects to the path ``/embed``) from one opened in its own tab.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from app.viewer.camera import PRESETS, follow_pose, preset
from app.viewer.ghost import ARM_MODES
from app.viewer.overlays import Overlays
from app.viewer.preview import ReferencePreview

log = logging.getLogger("lfd_studio.gui")

__all__ = ["ARM_CHOICES", "EMBED_PATH", "Display", "embed_seat", "is_embedded"]

#: What the panel's "Arm" dropdown offers.
ARM_CHOICES = ("auto", *ARM_MODES)
#: The websocket path the studio page's embedded view connects to.
EMBED_PATH = "/embed"


def _ws_path(server: viser.ViserServer, client: viser.ClientHandle) -> str:
    """The path ``client``'s websocket was opened on ("" when not known). viser has no
    public accessor for the request, so this reads its websocket server's live
    connection."""
    try:
        conns = server._websock_server._live_connections  # noqa: SLF001 - see the doc
        request = conns[client.client_id].request
        return str(getattr(request, "path", "") or "").split("?", 1)[0].rstrip("/")
    except (AttributeError, KeyError, TypeError):
        return ""


def is_embedded(server: viser.ViserServer, client: viser.ClientHandle) -> bool:
    """Whether ``client`` is the studio page's embedded view: its websocket was opened
    on :data:`EMBED_PATH` or below it (the page passes
    ``?websocket=ws://host:port/embed/<seat>``; viser serves its websocket on any
    path). False when the path is not known."""
    path = _ws_path(server, client)
    return path == EMBED_PATH or path.startswith(EMBED_PATH + "/")


def embed_seat(server: viser.ViserServer, client: viser.ClientHandle) -> str | None:
    """The seat of the page that embeds ``client`` (``/embed/<seat>``), or None."""
    path = _ws_path(server, client)
    seat = path[len(EMBED_PATH) + 1 :] if path.startswith(EMBED_PATH + "/") else ""
    return seat if 0 < len(seat) <= 64 and seat.replace("-", "").isalnum() else None


class Display:
    """Cameras, the arm's look and the preview plug (see the module doc).

    Args:
        scene: the cell's scene (:class:`~app.viewer.scene.StudioScene`; its
            ``set_arm``), or None.
        overlays: the shared overlays (what is drawn along the path).
        preview: the preview plug.
        mouth: where the jack's mouth is (the presets frame it): a function returning the
            live mouth (3,) [m] (the jack may move), or a fixed (3,) point [m].
    """

    def __init__(
        self,
        scene: Any,
        overlays: Overlays,
        preview: ReferencePreview,
        mouth: Callable[[], np.ndarray] | np.ndarray,
    ) -> None:
        self._scene, self.overlays, self.preview = scene, overlays, preview
        if callable(mouth):
            self._mouth: Callable[[], np.ndarray] = mouth
        else:
            fixed = np.asarray(mouth, dtype=float).copy()
            self._mouth = lambda: fixed
        self.arm_choice = "auto"
        self.arm = "solid"

    @property
    def mouth(self) -> np.ndarray:
        """(3,) the jack's mouth now [m], base frame (the presets frame it)."""
        return np.asarray(self._mouth(), dtype=float)

    # -- the arm ----------------------------------------------------------------------

    def set_arm(self, choice: str) -> str:
        """Choose the arm's look (one of :data:`ARM_CHOICES`); returns the look now."""
        if choice not in ARM_CHOICES:
            raise ValueError(f"unknown arm look {choice!r}; allowed: {', '.join(ARM_CHOICES)}")
        self.arm_choice = choice
        return self.sync()

    def wanted_arm(self) -> str:
        """The arm's look the choice gives now ("auto": ghost while something is drawn
        along the plug's path, else solid)."""
        if self.arm_choice != "auto":
            return self.arm_choice
        return "ghost" if self.overlays.along_path or self.preview.shown else "solid"

    def sync(self) -> str:
        """Apply :meth:`wanted_arm` to the scene (when it changed); returns it."""
        wanted = self.wanted_arm()
        if wanted != self.arm and self._scene is not None:
            self._scene.set_arm(wanted)
        self.arm = wanted
        return wanted

    # -- cameras (one browser each) ------------------------------------------------------

    def camera(self, client: viser.ClientHandle, name: str, plug: np.ndarray) -> None:
        """Move ``client``'s camera to the preset ``name`` (:data:`PRESETS`); ``plug``
        (3,) [m] is the plug tip now (for "follow")."""
        if name not in PRESETS:
            raise ValueError(f"unknown camera preset {name!r}; allowed: {', '.join(PRESETS)}")
        p = preset(name, self.mouth, plug)
        cam = client.camera
        with client.atomic():
            cam.up_direction = p.up
            cam.fov = float(np.deg2rad(p.fov_deg))
            cam.position = p.position
            cam.look_at = p.look_at  # after the position: the position setter shifts it

    def follow(self, client: viser.ClientHandle, plug: np.ndarray) -> None:
        """Keep ``client``'s camera on the plug tip ``plug`` (3,) [m], with its offset."""
        cam = client.camera
        if cam.update_timestamp == 0.0:  # no camera state from the browser yet
            return
        pose = follow_pose(cam.look_at, cam.position, plug)
        if pose is None:
            return
        look_at, position = pose
        with client.atomic():
            cam.position = position
            cam.look_at = look_at

    @staticmethod
    def camera_line(client: viser.ClientHandle, name: str) -> str:
        """The panel's camera line: the preset picked and where the browser reports its
        camera looks at, e.g. ``camera: jack · looking at (500.0, 0.0, 130.0) mm``."""
        cam = client.camera
        if cam.update_timestamp == 0.0:
            return f"camera: {name}"
        x, y, z = np.asarray(cam.look_at, dtype=float) * 1e3
        return f"camera: {name} · looking at ({x:.1f}, {y:.1f}, {z:.1f}) mm"

    # -- the preview plug ----------------------------------------------------------------

    def scrub(self, at: float) -> np.ndarray | None:
        """Put the preview plug at the reference's time ``at`` [s]; returns where."""
        return self.preview.scrub(at)

    def animate(self, on: bool) -> None:
        self.preview.play(on)

    def preview_line(self) -> str:
        """The panel's line about the preview plug (where its scene node is)."""
        shown = self.preview.shown_at()
        if shown is None:
            return "preview plug: learn or pick a model"
        at, duration, pos = shown
        x, y, z = (pos * 1e3).round(1)
        return f"preview plug: t = {at:.2f} s of {duration:.2f} s at ({x:.1f}, {y:.1f}, {z:.1f}) mm"
