"""Where the jack stands: its pose in the table plane, its frame, and placing it in the model.

The fixture (the jack on its slide) may stand anywhere in a box around its
default pose (``CellGeometry.jack_xy``, yaw 0): ``x`` and ``y`` within
+-60 mm of the default, ``yaw`` (about base +z, through the mouth's centre)
within +-30 deg. A :class:`FixturePose` is that offset from the default pose in
metres and radians; :meth:`FixturePose.from_mm_deg` and the ``*_mm`` /
``yaw_deg`` properties are for the edges (REST, CLI) that speak mm and degrees.

The jack frame (``R_base_jack``, origin): origin at the mouth's centre (the
fixture's slide at 0), x across the opening (the plug's 11.7 mm width), y
towards the latch side (the slide's axis: vibration and step shift act along
it), z out of the mouth (base +z). ``R_base_jack = Rz(yaw)``.

MuJoCo facts behind :class:`JackPlacement`: the pose is written into
``model.body_pos`` / ``model.body_quat`` of the ``fixture`` body (the slide
joint's axis is in the body frame, so it turns with it); the data's
positions follow at the next ``mj_forward``, but positions a caller cached
(the mouth, the slide axis) do not, so they are all derived here from the
pose.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from sim.cell.kinematics import R_DOWN
from sim.cell.scene import CellGeometry
from sim.errors import InvalidParameter

#: Allowed offsets of the fixture from its default pose: x and y [m], yaw [rad].
XY_RANGE = 0.060
YAW_RANGE = math.radians(30.0)
#: Default half-ranges of :func:`random_fixture_poses`: x and y [m], yaw [rad].
RANDOM_XY = 0.030
RANDOM_YAW = math.radians(15.0)
_SLACK = 1e-9  # so that 60 mm or 30 deg converted from the edges' units pass


def _range_text() -> str:
    return (
        f"x and y within +-{XY_RANGE * 1e3:g} mm of the default pose, "
        f"yaw within +-{math.degrees(YAW_RANGE):g} deg"
    )


@dataclass(frozen=True, kw_only=True)
class FixturePose:
    """The fixture's pose as an offset from its default pose, in the table plane.

    Attributes:
        x: offset along base X [m], within +-60 mm.
        y: offset along base Y [m], within +-60 mm.
        yaw: rotation about base +z through the mouth's centre [rad], within +-30 deg.

    Raises:
        InvalidParameter: a value is not finite or out of range (the message gives the range).
    """

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise InvalidParameter(f"fixture pose {name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise InvalidParameter(f"fixture pose {name} must be finite, got {value}")
            object.__setattr__(self, name, float(value))
        if abs(self.x) > XY_RANGE + _SLACK or abs(self.y) > XY_RANGE + _SLACK:
            raise InvalidParameter(
                f"fixture pose (x, y) = ({self.x * 1e3:g}, {self.y * 1e3:g}) mm is out of range; "
                f"allowed: {_range_text()}"
            )
        if abs(self.yaw) > YAW_RANGE + _SLACK:
            raise InvalidParameter(
                f"fixture pose yaw = {math.degrees(self.yaw):g} deg is out of range; "
                f"allowed: {_range_text()}"
            )

    @classmethod
    def from_mm_deg(cls, x_mm: float, y_mm: float, yaw_deg: float) -> FixturePose:
        """The pose from offsets in mm and degrees (the REST and CLI units)."""
        return cls(x=float(x_mm) / 1e3, y=float(y_mm) / 1e3, yaw=math.radians(float(yaw_deg)))

    @classmethod
    def coerce(cls, value: object) -> FixturePose:
        """A pose from a :class:`FixturePose`, a mapping ``{"x", "y", "yaw"}`` [m, m, rad]
        (missing keys 0) or 3 numbers ``(x, y, yaw)`` [m, m, rad]; None is the default."""
        if value is None:
            return cls()
        if isinstance(value, FixturePose):
            return value
        if isinstance(value, Mapping):
            unknown = set(value) - {"x", "y", "yaw"}
            if unknown:
                raise InvalidParameter(
                    f"fixture pose keys must be x, y, yaw [m, m, rad]; got {sorted(unknown)}"
                )
            return cls(**{str(k): v for k, v in value.items()})
        if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, str):
            arr = np.asarray(value, dtype=np.float64)
            if arr.shape == (3,):
                return cls(x=float(arr[0]), y=float(arr[1]), yaw=float(arr[2]))
        raise InvalidParameter(
            f"a fixture pose is {{'x', 'y', 'yaw'}} or 3 numbers [m, m, rad], got {value!r:.60}"
        )

    @property
    def x_mm(self) -> float:
        return self.x * 1e3

    @property
    def y_mm(self) -> float:
        return self.y * 1e3

    @property
    def yaw_deg(self) -> float:
        return math.degrees(self.yaw)

    @property
    def is_default(self) -> bool:
        return self.x == 0.0 and self.y == 0.0 and self.yaw == 0.0

    def as_dict(self) -> dict[str, float]:
        """``{"x", "y", "yaw"}`` [m, m, rad] (what a demonstration's metadata stores)."""
        return {"x": self.x, "y": self.y, "yaw": self.yaw}

    def as_mm_deg(self) -> dict[str, float]:
        """``{"x_mm", "y_mm", "yaw_deg"}`` for reports."""
        return {"x_mm": self.x_mm, "y_mm": self.y_mm, "yaw_deg": self.yaw_deg}


class Frame(NamedTuple):
    """A frame in the base frame: ``rotation`` (3, 3) ``R_base_frame`` (columns the
    frame's axes) and ``origin`` (3,) [m]."""

    rotation: np.ndarray
    origin: np.ndarray


def yaw_matrix(yaw: float) -> np.ndarray:
    """(3, 3) rotation about base +z by ``yaw`` [rad] (exactly the identity at 0)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def jack_frame(pose: FixturePose, geometry: CellGeometry | None = None) -> Frame:
    """The jack frame (mouth centre, slide at 0) of a fixture at ``pose``; see the module."""
    g = geometry or CellGeometry()
    x0, y0 = g.jack_xy
    origin = np.array([x0 + pose.x, y0 + pose.y, g.mouth_height])
    return Frame(rotation=yaw_matrix(pose.yaw), origin=origin)


def aligned_rotation(pose: FixturePose) -> np.ndarray:
    """(3, 3) TCP rotation for inserting into a jack at ``pose``: the plug pointing down,
    its latch side (+y) towards the jack's +y (``Rz(yaw) @ R_DOWN``)."""
    return yaw_matrix(pose.yaw) @ R_DOWN


def random_fixture_poses(
    count: int, seed: int, *, xy: float = RANDOM_XY, yaw: float = RANDOM_YAW
) -> list[FixturePose]:
    """``count`` poses drawn uniformly with x, y in [-xy, xy] [m] and yaw in [-yaw, yaw] [rad].

    Seeded from ``(seed, 1)`` so that the stream differs from the demonstrator's
    ``default_rng(seed)``. Raises :class:`InvalidParameter` when the half-ranges
    exceed the allowed pose range or ``count`` is not within [1, 1000].
    """
    if not 1 <= int(count) <= 1000:
        raise InvalidParameter(f"the number of random poses must be within [1, 1000], got {count}")
    if not (math.isfinite(xy) and 0.0 <= xy <= XY_RANGE + _SLACK):
        raise InvalidParameter(
            f"the random poses' x/y half-range must be within [0, {XY_RANGE * 1e3:g}] mm, "
            f"got {xy * 1e3:g} mm"
        )
    if not (math.isfinite(yaw) and 0.0 <= yaw <= YAW_RANGE + _SLACK):
        raise InvalidParameter(
            f"the random poses' yaw half-range must be within [0, {math.degrees(YAW_RANGE):g}] "
            f"deg, got {math.degrees(yaw):g} deg"
        )
    rng = np.random.default_rng((int(seed) & 0xFFFFFFFFFFFFFFFF, 1))
    u = rng.uniform(-1.0, 1.0, size=(int(count), 3))
    return [FixturePose(x=xy * a, y=xy * b, yaw=yaw * c) for a, b, c in u]


class JackPlacement:
    """The jack's pose in one model and what follows from it (recomputed on every move).

    Attributes:
        pose: the current :class:`FixturePose`.
        frame: the jack frame (slide at 0), see the module docstring.
        axis: (3,) the slide's direction in the base frame (the jack's y axis).
    """

    def __init__(self, model: mujoco.MjModel, geometry: CellGeometry) -> None:
        self._model = model
        self._geometry = geometry
        self._body = model.body("fixture").id
        self._home_site = model.site("fixture_home").id
        self.place(FixturePose())

    def place(self, pose: FixturePose) -> None:
        """Write ``pose`` into the model (the caller runs ``mj_forward`` afterwards)."""
        if not isinstance(pose, FixturePose):
            raise InvalidParameter(
                f"a fixture pose must be a sim.FixturePose, got {type(pose).__name__}"
            )
        m, g = self._model, self._geometry
        frame = jack_frame(pose, g)
        m.body_pos[self._body] = [frame.origin[0], frame.origin[1], 0.0]
        m.body_quat[self._body] = [math.cos(pose.yaw / 2), 0.0, 0.0, math.sin(pose.yaw / 2)]
        m.site_pos[self._home_site] = frame.origin
        self.pose = pose
        self.frame = frame
        self.axis = frame.rotation[:, 1].copy()

    def mouth(self, slide: float) -> np.ndarray:
        """(3,) mouth centre with the slide at ``slide`` [m] along :attr:`axis`."""
        return self.frame.origin + slide * self.axis

    def local(
        self, tip: np.ndarray, slide: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip positions (..., 3) [m] in the jack frame of the live fixture (slide (...) [m]):
        the (x, y, z) components, each (...) [m]."""
        tip = np.asarray(tip, dtype=np.float64)
        fix = np.asarray(slide, dtype=np.float64)[..., None]
        d = tip - (self.frame.origin + fix * self.axis)
        r = self.frame.rotation
        return (
            d[..., 0] * r[0, 0] + d[..., 1] * r[1, 0] + d[..., 2] * r[2, 0],
            d[..., 0] * r[0, 1] + d[..., 1] * r[1, 1] + d[..., 2] * r[2, 1],
            d[..., 0] * r[0, 2] + d[..., 1] * r[1, 2] + d[..., 2] * r[2, 2],
        )
