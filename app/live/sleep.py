"""Sleep: the live loop stops stepping the physics while nothing in the cell can move.

An idle live cell (no run, no recording, the handle not held, no fixture motion
asked for) whose arm has settled is at a fixed point of its physics: a step
changes its state by less than the solver's noise (every joint speed is below
1e-9 within a second of a reset), yet stepping it in real time, with a snapshot
after every tick, took the simulation thread about a tenth of a core.

The loop *sleeps* (as a physics engine lets a settled body sleep):
:class:`SleepGate` decides when: once every joint speed has
stayed below :data:`STILL_QVEL` for :data:`STILL_TICKS` ticks in a row while
the cell is idle. A sleeping tick advances the clocks (the cell's time, the
simulated clock, the step count) without stepping, and the loop republishes
its last snapshot with the new times (:func:`~app.live.snapshot.slept`).
Any command wakes it before the command is applied, and the physics resumes
from the state it slept in.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STILL_QVEL", "STILL_TICKS", "SleepGate"]

#: Joint speeds below this count as still [rad/s, m/s].
STILL_QVEL = 1e-7
#: Ticks in a row that the idle cell must be still before the loop sleeps (0.25 s).
STILL_TICKS = 25


class SleepGate:
    """Whether the live loop sleeps; ``slept_ticks`` counts the ticks it slept."""

    def __init__(self) -> None:
        self.sleeping = False
        self.slept_ticks = 0
        self._still = 0

    def wake(self) -> None:
        """Step the physics again (a command arrived)."""
        self.sleeping = False
        self._still = 0

    def after_tick(self, idle: bool, qvel: np.ndarray) -> bool:
        """Count a stepped tick; True when the loop sleeps from the next tick on.

        Args:
            idle: nothing but the physics could move the cell (no run, recording,
                held handle or fixture motion).
            qvel: the cell's joint speeds after the tick.
        """
        if not idle or qvel.size == 0 or float(np.abs(qvel).max()) >= STILL_QVEL:
            self._still = 0
            return False
        self._still += 1
        self.sleeping = self._still >= STILL_TICKS
        return self.sleeping
