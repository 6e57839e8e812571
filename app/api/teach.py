"""Teaching through REST: the same haptic path as the browser gizmo.

``grab`` anchors the handle to the TCP target, each ``move`` sets
``target = target_at_grab + scale * (handle - handle_at_grab)``, ``release``
lets go (the target stays). Every call is applied by the simulation thread
between two ticks and answers with the target now in force, and the force the
device plays back (its magnitude, its fraction of the warning level, the latch).

The control lease (:mod:`app.services.lease`): a request carrying the
``X-Studio-Seat`` header (the studio page's gamepad, SpaceMouse and keyboard) is
refused with 409 unless its seat holds control (``POST /api/teach/control``), and
renews the seat's lease; a request without it (a script) is not leased.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from fastapi import APIRouter

from app.api.deps import SeatDep, StudioDep
from app.schemas import ControlIn, ControlOut, GrabIn, MoveIn, ScaleIn, TeachOut
from app.services.lease import PAGE_TTL_S

router = APIRouter(prefix="/api/teach", tags=["teaching"])


def _out(st: StudioDep, **extra: Any) -> dict[str, Any]:
    snap = st.sim.snapshot()
    fb = snap.feedback
    return {
        "held": snap.held,
        "scale": snap.scale,
        "target": snap.state.target.tolist(),
        "clipped": snap.clipped,
        "force_magnitude": fb.magnitude,
        "force_fraction": fb.fraction,
        "force_level": fb.level,
        "latch": bool(snap.state.latch),
        "tick": snap.tick,
        **extra,
    }


@router.post("/grab", response_model=TeachOut, summary="Hold the handle")
def grab(st: StudioDep, seat: SeatDep = None, body: GrabIn | None = None) -> dict[str, Any]:
    """Anchors the handle at ``handle`` [m] (default: the TCP target) to the current
    TCP target. 409 while a run executes, or when the seat does not hold control."""
    st.lease.require(seat, "grabbing the handle")
    handle = None if body is None or body.handle is None else np.array(body.handle)
    st.sim.grab(handle)
    return _out(st)


@router.post("/move", response_model=TeachOut, summary="Move the held handle")
def move(body: MoveIn, st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """Moves the handle to ``handle`` [m]; the TCP target follows scaled (clipped to
    the workspace). 409 ``handle_not_held`` when the handle is released, 409 when the
    seat does not hold control."""
    st.lease.require(seat, "moving the handle")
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
def release(st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """The target stays where it is; grabbing again re-anchors."""
    st.lease.require(seat, "releasing the handle")
    st.sim.release()
    return _out(st)


@router.put("/scale", response_model=TeachOut, summary="Set the haptic scale")
def set_scale(body: ScaleIn, st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """Large for rough moves, small for fine insertion; live while held (no jump)."""
    st.lease.require(seat, "changing the scale")
    st.sim.set_scale(body.scale)
    return _out(st)


@router.post("/reset", response_model=TeachOut, summary="Move the arm back home")
def reset(st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """Resets the live cell to its home pose above the jack (handle released).
    409 while recording or while a run executes."""
    st.lease.require(seat, "resetting the cell")
    st.sim.reset()
    return _out(st)


def _control(st: StudioDep, seat: str | None) -> dict[str, Any]:
    return {"holder": st.lease.holder, "yours": st.lease.has(seat), "ttl_s": PAGE_TTL_S}


@router.get("/control", response_model=ControlOut, summary="Who holds control")
def control(st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """The holder's name (``null``: free) and whether the request's seat holds it."""
    return _control(st, seat)


@router.post("/control", response_model=ControlOut, summary="Take control for a page")
def take_control(body: ControlIn, st: StudioDep) -> dict[str, Any]:
    """Gives control to ``seat`` when it is free (or already its own); it lapses
    ``ttl_s`` after the seat's last request. 409 naming the holder otherwise."""
    if not st.lease.take(body.seat, body.name or f"page {body.seat[:4]}", PAGE_TTL_S):
        st.lease.require(body.seat, "taking control")
    return _control(st, body.seat)


@router.delete("/control", response_model=ControlOut, summary="Give control back")
def give_control(st: StudioDep, seat: SeatDep = None) -> dict[str, Any]:
    """Frees control if the request's seat holds it as a page (the handle is released
    first); a seat whose embedded 3-D view holds control keeps it."""
    if seat is not None and st.lease.has(seat):
        st.sim.release()
        st.lease.give_back(seat)
    return _control(st, seat)
