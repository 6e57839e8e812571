"""Sessions: named groups of demonstrations, models and runs."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, status

from app.api.deps import StudioDep
from app.schemas import SessionIn, SessionOut

router = APIRouter(prefix="/api/sessions", tags=["sessions"])


@router.get("", response_model=list[SessionOut], summary="Every session, oldest first")
def list_sessions(st: StudioDep) -> list[dict[str, Any]]:
    return st.store.sessions.list()


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=SessionOut,
    summary="Create a session",
)
def create_session(body: SessionIn, st: StudioDep) -> dict[str, Any]:
    """409 ``already_exists`` when the name is taken."""
    return st.store.sessions.get(st.store.sessions.create(body.name))


@router.get("/{session_id}", response_model=SessionOut, summary="One session")
def get_session(session_id: int, st: StudioDep) -> dict[str, Any]:
    return st.store.sessions.get(session_id)
