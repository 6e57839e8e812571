"""The cell's dimensions: :class:`CellGeometry` (plug, jack, fixture) [m]."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["CellGeometry"]


@dataclass(frozen=True, kw_only=True)
class CellGeometry:
    """Dimensions of the plug, the jack and the fixture [m].

    The part (the plug) is a box ``plug_width`` along X by ``plug_height`` along Y, or
    a cylinder of diameter ``plug_width`` (``plug_shape``), ``plug_chamfer`` bevelled
    at its tip; the latch tab (where ``latch``) sits on its +Y face. The hole (the
    jack) is the part's cross-section plus ``clearance`` per side (``clearance_y``
    along Y where given), a box opening for a box part, a ring of ``hole_segments``
    wall segments whose inscribed circle has that clearance for a cylinder; ``depth``
    is the insertion depth from the mouth to the floor, ``chamfer`` the mouth's bevel.
    A detent (``detent_depth`` below the mouth, where given) is a ridge on each Y wall
    that the part squeezes past by ``detent_interference`` against a contact stiffness
    ``detent_stiffness`` [N/m]: a force bump near full depth.

    ``plug_mount_yaw`` [rad] turns the plug's adapter on the flange about the flange
    axis: at 0 the Panda holds the plug pointing down with joint 7 at about 2.34 rad,
    0.56 rad below its 2.90 rad limit, so a jack yawed towards -30 deg at the far
    (-x, +y) corner of its range asks joint 7 for more than it has; pi centres joint 7
    (about -0.80 rad).
    """

    plug_width: float = 0.0117
    plug_height: float = 0.0080
    plug_length: float = 0.022
    plug_mass: float = 0.010
    clearance: float = 0.0002
    depth: float = 0.015
    chamfer: float = 0.0015
    wall: float = 0.003
    lip: float = 0.002
    recess: float = 0.0018
    tab_width: float = 0.004
    tab_length: float = 0.0109
    tab_thickness: float = 0.0006
    tab_hinge_height: float = 0.002
    tab_rest_deg: float = 8.0
    tab_max_deg: float = 12.0
    tab_stiffness: float = 0.15  # N m / rad
    friction: float = 0.3
    solref_timeconst: float = 0.004
    floor_solref_timeconst: float = 0.015
    jack_xy: tuple[float, float] = (0.50, 0.0)
    mouth_height: float = 0.10
    fixture_mass: float = 2.0
    fixture_travel: float = 0.02
    plug_mount_yaw: float = 0.0
    plug_shape: str = "box"
    plug_chamfer: float = 0.0
    clearance_y: float | None = None
    hole_segments: int = 24
    latch: bool = True
    detent_depth: float | None = None
    detent_interference: float = 0.0
    detent_stiffness: float = 0.0

    @property
    def opening(self) -> tuple[float, float]:
        """Half-widths of the hole along X and Y [m] (a round hole: its inscribed radius)."""
        cy = self.clearance if self.clearance_y is None else self.clearance_y
        if self.plug_shape == "cylinder":
            r = self.plug_width / 2 + self.clearance
            return (r, r)
        return (self.plug_width / 2 + self.clearance, self.plug_height / 2 + cy)

    @property
    def play(self) -> float:
        """The largest clearance per side [m]: what the controller cannot see through."""
        return max(self.clearance, self.clearance if self.clearance_y is None else self.clearance_y)

    @property
    def latch_depth(self) -> float:
        """Depth at which the tab's free end passes below the lip (the click) [m]."""
        return (
            self.tab_hinge_height
            + self.tab_length * math.cos(math.radians(self.tab_rest_deg))
            + self.lip
        )
