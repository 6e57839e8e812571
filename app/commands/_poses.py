"""Jack poses on the command line: ``"x_mm,y_mm,yaw_deg;..."``."""

from __future__ import annotations

import math

from sim.cell.fixture import FixturePose
from sim.errors import InvalidParameter

__all__ = ["parse_poses"]


def parse_poses(text: str, flag: str) -> list[FixturePose]:
    """``"x_mm,y_mm,yaw_deg;..."`` as jack poses (offsets from the default pose, x and y
    within +-60 mm, yaw within +-30 deg); errors name ``flag``."""
    poses = []
    for i, item in enumerate(part for part in text.split(";") if part.strip()):
        try:
            values = [float(f) for f in item.split(",")]
        except ValueError:
            values = []
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise InvalidParameter(
                f"{flag} entry {i + 1} ({item.strip()!r}) must be three numbers "
                '"x_mm,y_mm,yaw_deg"; entries are separated by ";"'
            )
        try:
            poses.append(FixturePose.from_mm_deg(*values))
        except InvalidParameter as exc:
            raise InvalidParameter(f"{flag} entry {i + 1}: {exc}") from None
    if not poses:
        raise InvalidParameter(f'{flag} needs at least one "x_mm,y_mm,yaw_deg"')
    return poses
