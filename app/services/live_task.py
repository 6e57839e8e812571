"""The live cell's task: the studio has one live cell, and it holds the task of the
session being taught.

The page (or any client) says which session the teacher works in with
``POST /api/sessions/{id}/activate`` (:func:`activate`). When that session's task is
not the live cell's, a new cell is built for it and swapped in by the simulation
thread between two ticks, and the 3-D view rebuilds its scene there (the old parts
leave, the new task's are drawn, new browsers' camera presets frame its mouth). The
swap is refused with 409 while a recording or a real-time run uses the live cell; a
real-time run of a session whose task the live cell does not hold is refused too
(:meth:`app.services.runs.RunService.start`). Headless work (synthesis, learning,
headless runs, experiments, sweeps) never uses the live cell: it builds the session's
task's cell in a worker.
"""

from __future__ import annotations

from typing import Any

from app.errors import Conflict
from app.services.core import Core
from app.services.tasks import session_task

__all__ = ["activate", "live_task"]


def live_task(st: Core) -> str:
    """The name of the task the live cell holds."""
    return str(st.sim.cell.task.name)


def activate(st: Core, session_id: int) -> dict[str, Any]:
    """Teach in session ``session_id``: the live cell holds its task afterwards.

    Returns:
        ``{"session_id", "task", "rebuilt"}`` (``rebuilt``: the cell was swapped).

    Raises:
        Conflict: a recording or a real-time run is in progress.
    """
    from sim import Cell, CellConfig

    task = session_task(st, session_id)
    out = {"session_id": session_id, "task": task.name, "rebuilt": False}
    if live_task(st) == task.name:
        return out
    runs = getattr(st, "runs", None)
    active = None if runs is None else runs.active
    if active is not None:
        raise Conflict(f"run {active} is active; the live cell's task changes once it ends")
    st.sim.check_idle("changing the live cell's task")  # before the cell is built
    cell = Cell(CellConfig(task=task))
    scene = st.scene

    def on_swap(new: Any) -> None:
        if scene is not None:
            scene.rebuild(new.model, new.jack_frame().origin)

    with st.control:
        st.sim.replace_cell(cell, on_swap)
    st.dry_runs.clear()
    out["rebuilt"] = True
    return out
