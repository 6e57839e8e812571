"""Synthetic demonstrations taught at several jack poses (seeded, no MuJoCo).

Each demonstration starts at its own start pose, swings to a pre-approach
point offset along the jack's x axis, hovers above the jack, descends to
the mouth and pushes in to full depth, all waypoints after the start fixed
in the jack's frame. The push has a force along the jack's -z and a small
friction along its x axis, so forces turn with the jack. The TCP
orientation is a fixed grasp relative to the jack. Phases run at random
speeds and the hand trembles (sub-millimetre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning import Frame

#: Waypoints in the jack frame [m]: pre-approach, hover, mouth, full depth.
PRE = np.array([-0.06, 0.0, 0.08])
HOVER = np.array([0.0, 0.0, 0.04])
MOUTH = np.zeros(3)
BOTTOM = np.array([0.0, 0.0, -0.015])
#: Grasp orientation relative to the jack (wxyz): tool z pointing down.
GRASP = np.array([0.0, 1.0, 0.0, 0.0])
#: Nominal phase durations [s]: swing, approach, descend, contact, insert, dwell.
_PHASES = (1.5, 1.0, 1.0, 0.4, 1.2, 0.6)


@dataclass(frozen=True)
class TPDemo:
    """Duck-typed like ``sim.teaching.demonstration.Demonstration``, plus its frames."""

    t: np.ndarray
    position: np.ndarray
    force: np.ndarray
    orientation: np.ndarray
    frames: dict[str, Frame]


def _minjerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])  # fmt: skip


def grasp_at(jack: Frame) -> np.ndarray:
    """(4,) the TCP orientation (wxyz) of the grasp at a jack pose."""
    return _quat_mul(jack.quaternion, GRASP)


def tp_demo(rng: np.random.Generator, start: Frame, jack: Frame, rate: float = 100.0) -> TPDemo:
    """One demonstration from ``start`` into ``jack``, sampled at ``rate`` Hz."""
    durations = np.array(_PHASES) * rng.uniform(0.75, 1.3, size=len(_PHASES))
    edges = np.concatenate([[0.0], np.cumsum(durations)])
    t = np.arange(0.0, edges[-1], 1.0 / rate)
    local = [PRE, HOVER, MOUTH, MOUTH, BOTTOM, BOTTOM]
    waypoints = [start.origin, *(jack.to_base(p[None])[0] for p in local)]
    pos = np.empty((t.shape[0], 3))
    force_local = np.zeros((t.shape[0], 3))
    peak = rng.uniform(8.0, 10.0)
    for k in range(len(_PHASES)):
        sel = (t >= edges[k]) & (t < edges[k + 1])
        s = (t[sel] - edges[k]) / durations[k]
        pos[sel] = waypoints[k] + _minjerk(s)[:, None] * (waypoints[k + 1] - waypoints[k])
        if k == 3:
            force_local[sel, 2] = -2.0 * s
        elif k == 4:
            force_local[sel, 2] = -(2.0 + (peak - 2.0) * np.exp(-(((s - 0.6) / 0.15) ** 2)))
            force_local[sel, 0] = 0.8
        elif k == 5:
            force_local[sel, 2] = -1.0
    freq = rng.uniform(6.0, 10.0, 3)
    phase = rng.uniform(0, 2 * np.pi, 3)
    pos += 1e-4 * np.sin(2 * np.pi * freq[None] * t[:, None] + phase[None])
    pos += rng.normal(0, 5e-5, pos.shape)
    force = jack.rotate_to_base(force_local) + rng.normal(0, 0.1, pos.shape)
    q = np.tile(grasp_at(jack), (t.shape[0], 1))
    return TPDemo(t=t, position=pos, force=force, orientation=q,
                  frames={"start": start, "jack": jack})  # fmt: skip


#: Jack poses (x, y, yaw) the demonstrations are taught at.
TAUGHT_JACKS = ((0.55, -0.08, -0.45), (0.48, 0.04, 0.05), (0.60, 0.10, 0.5))


def tp_demos(
    count: int = 3, seed: int = 0, rate: float = 100.0, jacks: tuple[tuple[float, ...], ...] = ()
) -> list[TPDemo]:
    """``count`` demonstrations at the jack poses ``jacks`` (default
    :data:`TAUGHT_JACKS`, cycled), each from a start near (0.35, 0, 0.3) m."""
    rng = np.random.default_rng(seed)
    poses = jacks or TAUGHT_JACKS
    out = []
    for k in range(count):
        x, y, yaw = poses[k % len(poses)]
        jack = Frame.planar(x, y, yaw, z=0.10)
        sx, sy, sz = np.array([0.35, 0.0, 0.30]) + rng.normal(0, 0.02, 3)
        start = Frame.planar(float(sx), float(sy), 0.0, z=float(sz))
        out.append(tp_demo(rng, start, jack, rate))
    return out
