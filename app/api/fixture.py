"""The live jack: ``GET``/``PUT /api/fixture`` (read, move it), ``POST /api/fixture/stop``."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.api.deps import StudioDep
from app.schemas import FixtureOut, FixturePoseIn
from app.services import fixture

router = APIRouter(prefix="/api/fixture", tags=["fixture"])


@router.get("", response_model=FixtureOut, summary="Where the live jack stands, what it does")
def get_fixture(st: StudioDep) -> dict[str, Any]:
    """Offsets from the default pose (x, y [mm], yaw [deg]), the mouth and the jack's axis;
    the disturbance's kind, amplitude, frequency, shift, whether it moves, when it stops
    (if asked) and whether a run that ended kept it (``keep_disturbance``)."""
    return fixture.fixture_out(st)


@router.put("", response_model=FixtureOut, summary="Move the live jack")
def put_fixture(body: FixturePoseIn, st: StudioDep) -> dict[str, Any]:
    """Moves the jack within +-60 mm (x, y) and +-30 deg (yaw) of its default pose; the
    arm goes back home. 409 while recording or while a run executes; 422 out of range.
    Runs, the dry run and playback use the pose the jack has when they start."""
    return fixture.set_fixture_pose(st, body)


@router.post("/stop", response_model=FixtureOut, summary="Stop the fixture's vibration")
def stop(st: StudioDep) -> dict[str, Any]:
    """Stops a vibration at its next zero crossing (at most half a period later, so the
    jack does not jump); a shift is a held offset and stays (POST /api/teach/reset moves
    it home). 409 while a run executes (the run owns its disturbance)."""
    return fixture.stop_disturbance(st)
