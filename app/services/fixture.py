"""The live fixture's disturbance: read it, stop it (the simulation thread does the work)."""

from __future__ import annotations

from typing import Any

from app.services.core import Core

__all__ = ["fixture_state", "stop_disturbance"]


def fixture_state(st: Core) -> dict[str, Any]:
    """The fixture's disturbance in the latest snapshot (:func:`app.live.fixture.fixture_info`)."""
    return dict(st.sim.snapshot().fixture)


def stop_disturbance(st: Core) -> dict[str, Any]:
    """Stop the fixture's vibration at its next zero crossing; returns the state with
    ``stops_at`` set (a shift or no disturbance: unchanged). 409 during a run."""
    return st.sim.stop_disturbance()
