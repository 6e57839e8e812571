"""Camera presets of the 3-D view: the whole cell, the jack close up, following the plug.

Pure geometry (numpy only). A preset is where a browser's camera looks from and
at, in the base frame (z up) [m], with its vertical field of view. The
*overview* (the starting camera of every browser) frames the arm, the jack and
the ~60 mm taught path above it at once, from the latch's (+y) side and a
little above, so the path is seen beside the arm rather than through it. The
*jack* close-up is the teaching view (the gizmo is large there). *follow*
looks at the plug from the close-up's direction and is moved with the plug by
the view loop (:func:`follow_pose` keeps the browser's own orbit offset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CAMERA_DIRECTION",
    "CAMERA_DISTANCE",
    "CAMERA_FOV_DEG",
    "PRESETS",
    "CameraPreset",
    "camera_pose",
    "follow_pose",
    "preset",
]

#: Close-up: distance from the point it looks at [m], direction from that point (base
#: frame, unnormalised), vertical FOV. In front of the jack on the latch's (+y) side
#: and only ~13 degrees above the plug: from higher up, the hand (16 cm wide, its
#: underside just above the plug's boot) hides the plug.
CAMERA_DISTANCE = 0.25
CAMERA_DIRECTION = (0.75, 0.45, 0.2)
CAMERA_FOV_DEG = 50.0
#: The close-up looks this far above the jack's mouth [m] (between the mouth and the
#: plug at its home pose 60 mm above it).
CAMERA_LIFT = 0.03
#: Overview: looks at a point this far from the jack's mouth (towards the arm's base
#: and up, the middle of the arm and the jack) [m], from this direction and distance.
OVERVIEW_CENTRE = (-0.1, 0.0, 0.18)
OVERVIEW_DIRECTION = (0.35, 1.0, 0.38)
OVERVIEW_DISTANCE = 1.2
#: Follow: distance from the plug [m] along the close-up's direction.
FOLLOW_DISTANCE = 0.16
#: The names of the presets, in the panel's order.
PRESETS = ("overview", "jack", "follow")


@dataclass(frozen=True, kw_only=True)
class CameraPreset:
    """A camera pose, base frame.

    Attributes:
        name: one of :data:`PRESETS`.
        look_at: (3,) the point looked at [m].
        position: (3,) the camera's position [m].
        up: (3,) the up direction (z).
        fov_deg: vertical field of view [deg].
    """

    name: str
    look_at: np.ndarray
    position: np.ndarray
    up: np.ndarray
    fov_deg: float = CAMERA_FOV_DEG


def _along(centre: np.ndarray, direction: tuple[float, ...], distance: float) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    return centre + distance * d / np.linalg.norm(d)


def camera_pose(focus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The jack close-up for a jack mouth at ``focus`` (3,) [m]: (look_at, position),
    each (3,) [m] in the base frame, framing the plug and the jack ~0.25 m away."""
    look_at = np.asarray(focus, dtype=float) + np.array([0.0, 0.0, CAMERA_LIFT])
    return look_at, _along(look_at, CAMERA_DIRECTION, CAMERA_DISTANCE)


def preset(name: str, mouth: np.ndarray, plug: np.ndarray | None = None) -> CameraPreset:
    """The preset ``name`` for the jack's mouth at ``mouth`` (3,) [m] and the plug tip at
    ``plug`` (3,) [m] (for "follow"; default 60 mm above the mouth).

    Raises:
        ValueError: ``name`` is not one of :data:`PRESETS`.
    """
    mouth = np.asarray(mouth, dtype=float)
    up = np.array([0.0, 0.0, 1.0])
    if name == "overview":
        look_at = mouth + np.asarray(OVERVIEW_CENTRE)
        position = _along(look_at, OVERVIEW_DIRECTION, OVERVIEW_DISTANCE)
    elif name == "jack":
        look_at, position = camera_pose(mouth)
    elif name == "follow":
        look_at = mouth + [0.0, 0.0, 0.06] if plug is None else np.asarray(plug, dtype=float)
        position = _along(look_at, CAMERA_DIRECTION, FOLLOW_DISTANCE)
    else:
        raise ValueError(f"unknown camera preset {name!r}; allowed: {', '.join(PRESETS)}")
    return CameraPreset(name=name, look_at=look_at, position=position, up=up)


def follow_pose(
    look_at: np.ndarray, position: np.ndarray, plug: np.ndarray, *, tolerance: float = 5e-4
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where a following camera goes when the plug is at ``plug`` (3,) [m]: the same
    offset from the point looked at as now (the browser may have orbited or zoomed), so
    ``(plug, plug + position - look_at)``; None when the plug is within ``tolerance``
    [m] of ``look_at`` (nothing to send)."""
    plug = np.asarray(plug, dtype=float)
    look_at = np.asarray(look_at, dtype=float)
    if float(np.linalg.norm(plug - look_at)) < tolerance:
        return None
    return plug, plug + (np.asarray(position, dtype=float) - look_at)
