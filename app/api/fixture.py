"""The jack's pose: ``GET /api/fixture`` and ``PUT /api/fixture``."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.api.deps import StudioDep
from app.schemas import FixtureOut, FixturePoseIn
from app.services import fixture

router = APIRouter(prefix="/api/fixture", tags=["fixture"])


@router.get("", response_model=FixtureOut, summary="Where the live jack stands")
def get_fixture(st: StudioDep) -> dict[str, Any]:
    """Offsets from the default pose (x, y [mm], yaw [deg]), the mouth and the jack's axis."""
    return fixture.fixture_out(st)


@router.put("", response_model=FixtureOut, summary="Move the live jack")
def put_fixture(body: FixturePoseIn, st: StudioDep) -> dict[str, Any]:
    """Moves the jack within +-60 mm (x, y) and +-30 deg (yaw) of its default pose; the
    arm goes back home. 409 while recording or while a run executes; 422 out of range.
    Runs, the dry run and playback use the pose the jack has when they start."""
    return fixture.set_fixture_pose(st, body)
