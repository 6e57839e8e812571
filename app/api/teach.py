"""Teaching through REST: the same haptic path as the browser gizmo.

``grab`` anchors the handle to the TCP target, each ``move`` sets
``target = target_at_grab + scale * (handle - handle_at_grab)``, ``release``
lets go (the target stays). Every call is applied by the simulation thread
between two ticks and answers with the target now in force.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from fastapi import APIRouter

from app.api.deps import StudioDep
from app.schemas import GrabIn, MoveIn, ScaleIn, TeachOut

router = APIRouter(prefix="/api/teach", tags=["teaching"])


def _out(st: StudioDep, **extra: Any) -> dict[str, Any]:
    snap = st.sim.snapshot()
    return {
        "held": snap.held,
        "scale": snap.scale,
        "target": snap.state.target.tolist(),
        "clipped": snap.clipped,
        **extra,
    }


@router.post("/grab", response_model=TeachOut, summary="Hold the handle")
def grab(st: StudioDep, body: GrabIn | None = None) -> dict[str, Any]:
    """Anchors the handle at ``handle`` [m] (default: the TCP target) to the current
    TCP target. 409 while a run executes."""
    handle = None if body is None or body.handle is None else np.array(body.handle)
    st.sim.grab(handle)
    return _out(st)


@router.post("/move", response_model=TeachOut, summary="Move the held handle")
def move(body: MoveIn, st: StudioDep) -> dict[str, Any]:
    """Moves the handle to ``handle`` [m]; the TCP target follows scaled (clipped to
    the workspace). 409 ``handle_not_held`` when the handle is released."""
    result = st.sim.move(np.array(body.handle))
    return _out(
        st,
        target=result.target.tolist(),
        clipped=result.clipped,
        queued_tick=result.queued_tick,
        applied_tick=result.applied_tick,
        handle_to_target_ticks=result.applied_tick - result.queued_tick,
    )


@router.post("/release", response_model=TeachOut, summary="Let go of the handle")
def release(st: StudioDep) -> dict[str, Any]:
    """The target stays where it is; grabbing again re-anchors."""
    st.sim.release()
    return _out(st)


@router.put("/scale", response_model=TeachOut, summary="Set the haptic scale")
def set_scale(body: ScaleIn, st: StudioDep) -> dict[str, Any]:
    """Large for rough moves, small for fine insertion; live while held (no jump)."""
    st.sim.set_scale(body.scale)
    return _out(st)


@router.post("/reset", response_model=TeachOut, summary="Move the arm back home")
def reset(st: StudioDep) -> dict[str, Any]:
    """Resets the live cell to its home pose above the jack (handle released).
    409 while recording or while a run executes."""
    st.sim.reset()
    return _out(st)
