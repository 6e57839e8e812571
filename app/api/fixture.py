"""The live fixture: what its disturbance does now, and stopping it."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.api.deps import StudioDep
from app.schemas import FixtureOut
from app.services import fixture

router = APIRouter(prefix="/api/fixture", tags=["fixture"])


@router.get("", response_model=FixtureOut, summary="The live fixture's disturbance")
def get_fixture(st: StudioDep) -> dict[str, Any]:
    """Kind, amplitude, frequency, shift, whether it moves, when it stops (if asked) and
    whether a run that ended kept it (``keep_disturbance``)."""
    return fixture.fixture_state(st)


@router.post("/stop", response_model=FixtureOut, summary="Stop the fixture's vibration")
def stop(st: StudioDep) -> dict[str, Any]:
    """Stops a vibration at its next zero crossing (at most half a period later, so the
    jack does not jump); a shift is a held offset and stays (POST /api/teach/reset moves
    it home). 409 while a run executes (the run owns its disturbance)."""
    return fixture.stop_disturbance(st)
