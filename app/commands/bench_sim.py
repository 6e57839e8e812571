"""``lfd-studio bench sim``: real-time factor of the cell and the controller's cost.

Figures (one JSON object):
    rtf_free: sim seconds per wall second, impedance control at 1 kHz, free motion.
    rtf_contact: the same with the plug pressed to full depth in the jack.
    rtf_bare_contact: the same contact scene stepped with bare ``mj_step`` (no controller).
    controller_us: wall time of one controller evaluation [us].
    overhead_ratio: rtf_contact / rtf_bare_contact.
    task: the assembly task the cell holds (``--task NAME|FILE.toml``, default RJ45).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from app.commands._report import print_figures
from app.commands._task import cell_of, task_from
from sim import Task, straight_insertion


def _rtf(fn, steps: int, dt: float, reps: int = 3) -> float:
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn(steps)
        best = min(best, time.perf_counter() - t0)
    return steps * dt / best


def measure(steps: int = 5000, task: Task | None = None) -> dict[str, float | str]:
    """The figures of the module docstring, in a cell of ``task`` (None: RJ45)."""
    cell = cell_of(task or task_from(None))
    dt = cell.config.timestep
    cell.reset()
    cell.set_target(cell.home_position + [0.02, 0.01, 0.0])  # free motion, target offset
    rtf_free = _rtf(cell.advance, steps, dt)

    straight_insertion(cell, offset=(0.0, 0.0))  # ends pressed at full depth
    assert cell.state().success, "bench scene did not reach full depth"
    m, d = cell.model, cell.data
    snapshot = mujoco.MjData(m)
    mujoco.mj_copyData(snapshot, m, d)
    rtf_contact = _rtf(cell.advance, steps, dt)

    mujoco.mj_copyData(d, m, snapshot)

    def bare(n: int) -> None:
        for _ in range(n):
            mujoco.mj_step(m, d)

    rtf_bare = _rtf(bare, steps, dt)
    mujoco.mj_copyData(d, m, snapshot)
    ctrl = cell.controller
    target, rot = cell.target, np.eye(3)
    n = 20_000
    t0 = time.perf_counter()
    for _ in range(n):
        ctrl.compute(d, target, rot)
    controller_us = (time.perf_counter() - t0) / n * 1e6
    return {
        "task": cell.task.name,
        "rtf_free": round(rtf_free, 2),
        "rtf_contact": round(rtf_contact, 2),
        "rtf_bare_contact": round(rtf_bare, 2),
        "controller_us": round(controller_us, 2),
        "overhead_ratio": round(rtf_contact / rtf_bare, 3),
        "contacts": int(d.ncon),
        "timestep_s": dt,
    }


def main(args: argparse.Namespace) -> int:
    print_figures(measure(task=task_from(getattr(args, "task", None))), as_json=args.json)
    return 0
