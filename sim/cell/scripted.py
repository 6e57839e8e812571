"""A scripted straight insertion: approach above the mouth, descend at constant speed.

Used by ``lfd-studio run``, the cell's tests and ``bench sim``. It sets TCP
targets directly (it is a controller test, not a demonstration; the human-like
demonstrator drives the haptic input instead).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.cell.core import Cell
from sim.cell.fixture import aligned_rotation


@dataclass(frozen=True, kw_only=True)
class InsertionTrace:
    """Per-step trace of a scripted insertion (base frame, SI units).

    Attributes:
        t: (n,) time [s]. depth: (n,) insertion depth [m].
        force: (n, 3) compensated wrist force [N]. latch_angle: (n,) [rad].
        success: full depth with latch at the end. final_depth: [m].
        peak_force: max |F| [N]. latch_seen: the latch engaged at some point.
    """

    t: np.ndarray
    depth: np.ndarray
    force: np.ndarray
    latch_angle: np.ndarray
    success: bool
    final_depth: float
    peak_force: float
    latch_seen: bool


def straight_insertion(
    cell: Cell,
    *,
    offset: tuple[float, float] = (0.0, 0.0),
    start_height: float = 0.004,
    speed: float = 0.004,
    overshoot: float = 0.003,
    settle_steps: int = 1500,
    hold_steps: int = 500,
) -> InsertionTrace:
    """Move above the mouth with a lateral ``offset`` [m] (in the jack's frame), turned to
    the jack's yaw, then descend at ``speed`` [m/s] to ``overshoot`` below the floor and
    hold. The cell is reset first (the jack keeps its pose)."""
    cell.reset()
    mouth = cell.mouth_position()
    rot = cell.jack_frame().rotation
    dx, dy = (rot @ [offset[0], offset[1], 0.0])[:2]
    cell.set_target(mouth + [dx, dy, start_height], aligned_rotation(cell.fixture_pose))
    cell.advance(settle_steps)
    z1 = -cell.geometry.depth - overshoot
    n = round((start_height - z1) / speed / cell.config.timestep)
    ts, ds, fs, angles = [], [], [], []
    s = cell.state()
    latch_seen = False
    for i in range(n + hold_steps):
        z = start_height + (z1 - start_height) * min(1.0, i / n)
        cell.set_target(mouth + [dx, dy, z])
        s = cell.step(1)
        ts.append(s.time)
        ds.append(s.depth)
        fs.append(s.force)
        angles.append(s.latch_angle)
        latch_seen |= s.latch
    force = np.array(fs)
    return InsertionTrace(
        t=np.array(ts),
        depth=np.array(ds),
        force=force,
        latch_angle=np.array(angles),
        success=s.success,
        final_depth=s.depth,
        peak_force=float(np.linalg.norm(force, axis=1).max()),
        latch_seen=latch_seen,
    )
