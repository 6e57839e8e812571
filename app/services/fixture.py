"""The jack's pose in the live cell: read it, move it (REST and the viser panel)."""

from __future__ import annotations

from typing import Any

from app.schemas import FIXTURE_XY_MM, FIXTURE_YAW_DEG, FixturePoseIn
from app.services.core import Core
from sim.fixture import FixturePose

__all__ = ["fixture_out", "set_fixture_pose"]


def fixture_out(st: Core) -> dict[str, Any]:
    """The live jack's pose in mm/deg with its mouth, axis and the allowed range."""
    cell = st.sim.cell
    pose = cell.fixture_pose
    return {
        **pose.as_mm_deg(),
        "default": pose.is_default,
        "mouth": cell.jack_frame().origin.tolist(),
        "axis": cell.jack_axis.tolist(),
        "range": {"x_mm": FIXTURE_XY_MM, "y_mm": FIXTURE_XY_MM, "yaw_deg": FIXTURE_YAW_DEG},
    }


def set_fixture_pose(st: Core, body: FixturePoseIn) -> dict[str, Any]:
    """Move the live jack (the arm goes home); 409 while recording or running, 422 out
    of range."""
    pose = FixturePose.from_mm_deg(body.x_mm, body.y_mm, body.yaw_deg)
    with st.control:
        st.sim.set_fixture_pose(pose)
    return fixture_out(st)
