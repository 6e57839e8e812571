"""The live jack: where it stands and what its disturbance does (REST and the viser panel).

Moving it and stopping its disturbance are commands the simulation thread
applies between two ticks (:mod:`app.live.commands`); the disturbance's state
is read from the latest snapshot (:func:`app.live.fixture.fixture_info`).
"""

from __future__ import annotations

from typing import Any

from app.schemas import FIXTURE_XY_MM, FIXTURE_YAW_DEG, FixturePoseIn
from app.services.core import Core
from sim.cell.fixture import FixturePose

__all__ = ["fixture_out", "set_fixture_pose", "stop_disturbance"]


def _pose(st: Core) -> dict[str, Any]:
    cell = st.sim.cell
    pose = cell.fixture_pose
    return {
        **pose.as_mm_deg(),
        "default": pose.is_default,
        "mouth": cell.jack_frame().origin.tolist(),
        "axis": cell.jack_axis.tolist(),
        "range": {"x_mm": FIXTURE_XY_MM, "y_mm": FIXTURE_XY_MM, "yaw_deg": FIXTURE_YAW_DEG},
    }


def fixture_out(st: Core) -> dict[str, Any]:
    """The live jack's pose in mm/deg (mouth, axis, the allowed range) and its disturbance
    (kind, amplitude, frequency, shift, moving, stops_at, kept, offset)."""
    return {**dict(st.sim.snapshot().fixture), **_pose(st)}


def set_fixture_pose(st: Core, body: FixturePoseIn) -> dict[str, Any]:
    """Move the live jack (the arm goes home); 409 while recording or running, 422 out
    of range."""
    pose = FixturePose.from_mm_deg(body.x_mm, body.y_mm, body.yaw_deg)
    with st.control:
        st.sim.set_fixture_pose(pose)
    return fixture_out(st)


def stop_disturbance(st: Core) -> dict[str, Any]:
    """Stop the fixture's vibration at its next zero crossing; returns the state with
    ``stops_at`` set (a shift or no disturbance: unchanged). 409 during a run."""
    return {**st.sim.stop_disturbance(), **_pose(st)}
