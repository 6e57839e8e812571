"""The live fixture's disturbance: what it does now, and how it stops without a jolt.

A vibration left running after a run ends keeps shaking the jack against the
seated plug (a force spike every period). Switching it off at an arbitrary
instant would step the slide's set point by up to the amplitude, so it stops
at the vibration's next zero crossing instead (:func:`rest_time`): there the
set point is back at home and only the velocity (``2 pi f A``, at most
157 mm/s for the cell's 5 mm at 5 Hz, 6 mm/s for the paper's 1 mm at 1 Hz) is
dropped, which the fixture's stiff, overdamped slide absorbs within a few
milliseconds and a few micrometres. The simulation thread applies the stop
between two physics steps (:func:`steps_until`), so it lands within 1 ms of
the crossing. A shift is a step to a held offset: once made, nothing moves,
so there is nothing to stop (a cell reset moves the fixture home).
Units: s, m (``*_mm`` fields in mm), Hz.
"""

from __future__ import annotations

import math
from typing import Any

from sim.cell.disturbance import Disturbance

__all__ = ["fixture_info", "moving", "rest_time", "steps_until"]


def moving(dist: Disturbance, now: float) -> bool:
    """Whether the disturbance moves the fixture at ``now`` or later (a vibration, or
    a shift not finished yet)."""
    if dist.kind == "vibration":
        return True
    if dist.kind == "shift":
        return now < dist.onset + dist.shift_time
    return False


def rest_time(dist: Disturbance, now: float) -> float | None:
    """When the fixture motion can stop without a step in the slide's set point: the
    vibration's first zero crossing at or after ``now`` [s] (its onset when that is
    later); None when nothing is to stop (none, or a shift)."""
    if dist.kind != "vibration" or dist.frequency <= 0.0:
        return None
    if now <= dist.onset:
        return dist.onset
    half = 0.5 / dist.frequency
    return dist.onset + math.ceil((now - dist.onset) / half - 1e-9) * half


def steps_until(stop_at: float | None, now: float, dt: float, n: int) -> int | None:
    """Physics steps of ``dt`` [s] from ``now`` [s] before the stop at ``stop_at`` [s]
    falls due, when that is within the next ``n`` steps; None otherwise."""
    if stop_at is None:
        return None
    k = max(0, math.ceil((stop_at - now) / dt - 1e-6))
    return k if k < n else None


def fixture_info(
    dist: Disturbance, now: float, offset: float, stop_at: float | None, kept: bool
) -> dict[str, Any]:
    """The live fixture as JSON: its disturbance's ``kind``, ``amplitude_mm``,
    ``frequency_hz``, ``shift_mm``, whether it ``moving`` now, the cell time it
    ``stops_at`` [s] (a stop requested, None otherwise), whether a run ``kept`` it
    after it ended, and the fixture's ``offset_mm`` from home along Y."""
    return {
        "kind": dist.kind,
        "amplitude_mm": dist.amplitude * 1e3,
        "frequency_hz": dist.frequency,
        "shift_mm": dist.shift * 1e3,
        "moving": moving(dist, now),
        "stops_at": stop_at,
        "kept": kept,
        "offset_mm": offset * 1e3,
    }
