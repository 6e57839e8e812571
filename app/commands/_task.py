"""``--task NAME|FILE.toml`` on the command line: the task, its cell, a model's task.

A built-in name (``rj45``, ``usb_a``, ``peg_round_8``, ``peg_round_12``,
``peg_rect_12``) or a TOML file a user writes (the format of :mod:`sim.cell.task`).
Errors are one readable line naming the flag (:func:`app.cli.main` makes them exit 2).
"""

from __future__ import annotations

from typing import Any

from sim import BUILTIN_TASKS, Cell, CellConfig, InvalidParameter, Task, load_task
from sim.cell.fixture import FixturePose

__all__ = ["TASK_HELP", "cell_of", "model_task", "task_from"]

#: The flag's help text.
TASK_HELP = f"assembly task: {', '.join(BUILTIN_TASKS)}, or a FILE.toml (default rj45)"


def task_from(ref: str | None, flag: str = "--task") -> Task:
    """The task ``ref`` names (None: RJ45); a bad name or file names ``flag``."""
    try:
        return load_task(ref)
    except InvalidParameter as exc:
        raise InvalidParameter(f"{flag}: {exc}") from None


def model_task(model: Any, ref: str | None) -> Task:
    """The task to execute ``model`` on: ``ref`` where given (``--task``), else the task
    it was taught on (``model.assembly_task``; a model that names none is RJ45's).

    Raises:
        InvalidParameter: ``ref`` is bad, or the model names a task that is not built in
            and ``--task`` does not give its file.
    """
    if ref is not None:
        return task_from(ref)
    taught = getattr(model, "assembly_task", None)
    if taught is None or taught in BUILTIN_TASKS:
        return load_task(taught)
    raise InvalidParameter(
        f"the model was taught on task {taught!r}, which is not built in "
        f"({', '.join(BUILTIN_TASKS)}): pass --task FILE.toml with its specification"
    )


def cell_of(task: Task, pose: FixturePose | None = None) -> Cell:
    """A new cell of ``task``, its jack at ``pose`` (None: the default pose)."""
    cell = Cell(CellConfig(task=task))
    if pose is not None:
        cell.set_fixture_pose(pose)
    return cell
