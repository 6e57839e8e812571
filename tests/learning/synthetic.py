"""Synthetic demonstrations for the learning tests (seeded, no MuJoCo).

``insertion_demos`` imitates a human teaching an RJ45 insertion: approach
from a varying start to above the jack, descend to the jack's mouth, push
in against a force peak (the latch), dwell at full depth. Every phase runs
at its own random speed and the hand trembles (6-10 Hz, sub-millimetre),
while all demonstrations converge on the same jack, so the spread shrinks
near it.

``warped_demos`` is a smooth multi-phase 6-channel base signal seen through
known monotone time warps, for checking that alignment recovers them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning import Trajectory

#: The jack's mouth in the base frame [m] and the full insertion depth [m].
JACK = np.array([0.55, 0.0, 0.10])
DEPTH = 0.015
HOVER = 0.04  # height above the mouth where the descent starts [m]

#: Nominal phase durations [s]: approach, descend, contact, insert, dwell.
_PHASES = (2.0, 1.2, 0.5, 1.5, 0.8)


@dataclass(frozen=True)
class Demo:
    """Duck-typed like ``sim.teaching.demonstration.Demonstration`` (t, position, force)."""

    t: np.ndarray
    position: np.ndarray
    force: np.ndarray


def _minjerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def insertion_demo(rng: np.random.Generator, rate: float = 100.0) -> Demo:
    """One demonstration sampled at ``rate`` Hz."""
    durations = np.array(_PHASES) * rng.uniform(0.7, 1.4, size=len(_PHASES))
    edges = np.concatenate([[0.0], np.cumsum(durations)])
    t = np.arange(0.0, edges[-1], 1.0 / rate)
    start = JACK + np.array([-0.08, -0.05, 0.15]) + rng.normal(0, 0.015, 3)
    hover = JACK + np.array([0, 0, HOVER]) + rng.normal(0, 0.002, 3)
    mouth = JACK + np.array([*rng.normal(0, 0.0003, 2), 0.0])
    bottom = mouth - np.array([0, 0, DEPTH])
    waypoints = [start, hover, mouth, mouth, bottom, bottom]
    pos = np.empty((t.shape[0], 3))
    force = np.zeros((t.shape[0], 3))
    peak = rng.uniform(8.0, 12.0)
    for k in range(len(_PHASES)):
        sel = (t >= edges[k]) & (t < edges[k + 1])
        s = (t[sel] - edges[k]) / durations[k]
        pos[sel] = waypoints[k] + _minjerk(s)[:, None] * (waypoints[k + 1] - waypoints[k])
        if k == 2:  # contact: force builds up at the mouth
            force[sel, 2] = 2.0 * s
        elif k == 3:  # insertion: peak at the latch (60 % depth), then drop
            force[sel, 2] = 2.0 + (peak - 2.0) * np.exp(-(((s - 0.6) / 0.12) ** 2))
        elif k == 4:
            force[sel, 2] = 1.0 + np.exp(-5 * s)
    freq = rng.uniform(6.0, 10.0, 3)
    phase = rng.uniform(0, 2 * np.pi, 3)
    tremor = 3e-4 * np.sin(2 * np.pi * freq[None] * t[:, None] + phase[None])
    pos += tremor + rng.normal(0, 1e-4, pos.shape)
    force += rng.normal(0, 0.15, force.shape)
    return Demo(t=t, position=pos, force=force)


def insertion_demos(
    count: int = 6, seed: int = 0, rates: tuple[float, ...] = (100.0,)
) -> list[Demo]:
    """``count`` demonstrations; demo ``k`` is sampled at ``rates[k % len(rates)]``."""
    rng = np.random.default_rng(seed)
    return [insertion_demo(rng, rates[k % len(rates)]) for k in range(count)]


def _base(u: np.ndarray) -> np.ndarray:
    """(n, 6) smooth multi-phase signal on base time u in [0, 1]."""
    k = np.arange(1, 4)
    pos = np.column_stack([np.sin(2 * np.pi * kk * u + kk) for kk in k])
    frc = np.column_stack([np.cos(3 * np.pi * kk * u**2) for kk in k])
    return np.hstack([pos, frc])


def random_warp(rng: np.random.Generator, n_knots: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Monotone piecewise-linear warp: knots (demo time fraction, base time)."""
    x = np.linspace(0, 1, n_knots + 1)
    y = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, n_knots))])
    return x, y / y[-1]


@dataclass(frozen=True)
class Warped:
    """Demonstrations with known warps: ``base_time[d]`` (n_d,) is the base time
    in [0, 1] of each sample of demo ``d``."""

    demos: list[Trajectory]
    base_time: list[np.ndarray]


def warped_demos(count: int, samples: int, seed: int = 0, noise: float = 0.01) -> Warped:
    """``count`` demos of about ``samples`` samples (1 s each at varying rates)."""
    rng = np.random.default_rng(seed)
    demos, base_times = [], []
    for _ in range(count):
        n = int(samples * rng.uniform(0.9, 1.1))
        tau = np.linspace(0, 1, n)
        x, y = random_warp(rng)
        u = np.interp(tau, x, y)
        sig = _base(u) + rng.normal(0, noise, (n, 6))
        demos.append(Trajectory(t=tau, position=sig[:, :3], force=sig[:, 3:]))
        base_times.append(u)
    return Warped(demos=demos, base_time=base_times)
