"""Assembly tasks: the built-in ones and those a user defines (a specification as JSON)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, status

from app.api.deps import StudioDep
from app.schemas.tasks import TaskOut
from app.services import tasks

router = APIRouter(prefix="/api/tasks", tags=["tasks"])


@router.get("", response_model=list[TaskOut], summary="Every task: built-in, then the user's")
def list_tasks(st: StudioDep) -> list[dict[str, Any]]:
    """Each with its summary (dimensions, clearance and band in mm) and specification."""
    return tasks.list_tasks(st)


@router.get("/{name}", response_model=TaskOut, summary="One task")
def get_task(name: str, st: StudioDep) -> dict[str, Any]:
    """404 naming the tasks there are."""
    return tasks.get_task(st, name)


@router.post(
    "", status_code=status.HTTP_201_CREATED, response_model=TaskOut, summary="Define a task"
)
def create_task(
    st: StudioDep,
    spec: Annotated[
        dict[str, Any],
        Body(
            description="the task's specification (mm, g, s): name, description, part, hole, "
            "latch or detent, success, plan (the format of a task's TOML file, as JSON)"
        ),
    ],
) -> dict[str, Any]:
    """A specification that does not hold (a part that does not fit its hole, a
    negative clearance, an unknown field...) is 422 ``invalid_parameter`` naming the
    field and what is allowed; a name that a built-in or stored task has is 409."""
    return tasks.create_task(st, spec)
