"""The task service: the assembly tasks a session can be taught (built-in and user-defined).

A task is named once: the built-in ones (:data:`sim.BUILTIN_TASKS`) and those a user
posts (their specification, as :meth:`sim.Task.from_dict` reads it, kept in the
store's ``tasks`` table, so they survive restarts). Every cell a session's work
builds (synthesis, learning's dry run, runs, experiments, sweeps) is built for the
task that :func:`session_task` names.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from app.errors import Conflict, Missing, Unprocessable
from app.services.core import Core
from app.store import DEFAULT_TASK, NotFound, Store
from sim import BUILTIN_TASKS, Task

__all__ = [
    "check_model_task",
    "create_task",
    "get_task",
    "list_tasks",
    "model_task",
    "resolve",
    "session_task",
    "task_names",
]


def task_names(store: Store) -> list[str]:
    """Every task's name: the built-in ones, then the user's, oldest first."""
    return [*BUILTIN_TASKS, *(t["name"] for t in store.tasks.list())]


def _lookup(store: Store, name: str) -> Task | None:
    if name in BUILTIN_TASKS:
        return BUILTIN_TASKS[name]
    try:
        return Task.from_dict(store.tasks.get(name)["spec"])
    except NotFound:
        return None


def resolve(store: Store, name: str) -> Task:
    """Task ``name``; 422 ``unprocessable`` naming the tasks there are otherwise."""
    task = _lookup(store, name)
    if task is None:
        raise Unprocessable(
            f"unknown task {name!r}; allowed: {task_names(store)} (define one with POST /api/tasks)"
        )
    return task


def _out(task: Task, *, builtin: bool) -> dict[str, Any]:
    return {
        "name": task.name,
        "builtin": builtin,
        "summary": task.summary(),
        "spec": task.as_dict(),
    }


def list_tasks(st: Core) -> list[dict[str, Any]]:
    """Every task with its summary (dimensions in mm) and specification."""
    out = [_out(t, builtin=True) for t in BUILTIN_TASKS.values()]
    for row in st.store.tasks.list():
        out.append(_out(Task.from_dict(row["spec"]), builtin=False))
    return out


def get_task(st: Core, name: str) -> dict[str, Any]:
    """Task ``name``; 404 naming the tasks there are."""
    task = _lookup(st.store, name)
    if task is None:
        raise Missing(f"task {name!r} not found; existing tasks: {task_names(st.store)}")
    return _out(task, builtin=name in BUILTIN_TASKS)


def create_task(st: Core, spec: Mapping[str, Any]) -> dict[str, Any]:
    """Validate ``spec`` (:meth:`sim.Task.from_dict`: a bad one raises
    :class:`sim.InvalidParameter` naming the field and what is allowed, a 422) and keep
    it; 409 when a built-in or stored task has its name."""
    task = Task.from_dict(spec)
    if _lookup(st.store, task.name) is not None:
        raise Conflict(
            f"a task called {task.name!r} already exists; task names are unique "
            f"(taken: {task_names(st.store)})"
        )
    st.store.tasks.add(task.name, task.as_dict())
    return _out(task, builtin=False)


def session_task(st: Core, session_id: int) -> Task:
    """The assembly task of session ``session_id``."""
    return resolve(st.store, str(st.store.sessions.get(session_id)["task"]))


def model_task(model: Any) -> str:
    """The task a learned model was taught on (a model from before tasks: the RJ45 jack)."""
    return str(getattr(model, "assembly_task", None) or DEFAULT_TASK)


def check_model_task(model: Any, task: Task, where: str) -> None:
    """Refuse a model taught on another task than ``task`` (422, naming both)."""
    taught = model_task(model)
    if taught != task.name:
        from sim import InvalidParameter

        raise InvalidParameter(
            f"the model was taught on task {taught!r} but {where} holds task {task.name!r}; "
            f"execute it in a session of task {taught!r}"
        )
