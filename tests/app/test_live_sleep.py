"""The live loop sleeps while the idle cell is at rest, keeps its clocks, and wakes on a command.

A real :class:`~app.live.SimThread` on a real cell, in this process (no server).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.live import SimThread
from app.live.sleep import STILL_QVEL, STILL_TICKS, SleepGate
from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from tests.support import wait_for


@pytest.fixture(scope="module")
def sim():
    loop = SimThread(Cell())
    loop.start()
    yield loop
    loop.stop()


def _asleep(sim: SimThread) -> bool:
    return sim.stats()["sleeping"]


def test_the_gate_sleeps_only_after_enough_still_idle_ticks():
    gate, still, moving = SleepGate(), np.full(9, STILL_QVEL / 2), np.full(9, STILL_QVEL / 2)
    moving[4] = 2 * STILL_QVEL
    for _ in range(STILL_TICKS - 1):
        assert not gate.after_tick(True, still)
    assert not gate.after_tick(True, moving)  # one joint moving starts the count again
    assert not any(gate.after_tick(True, still) for _ in range(STILL_TICKS - 1))
    assert gate.after_tick(True, still) and gate.sleeping
    gate.wake()
    assert not gate.sleeping
    assert not any(gate.after_tick(False, still) for _ in range(3 * STILL_TICKS))


def test_an_idle_cell_at_rest_sleeps_with_its_clocks_running(sim):
    sim.reset()
    wait_for(lambda: _asleep(sim), bool, timeout=10)
    slept0 = sim.stats()["slept_ticks"]
    a = sim.snapshot()
    time.sleep(0.5)  # the thing measured: half a second of real time asleep
    b = sim.snapshot()
    assert sim.stats()["slept_ticks"] > slept0
    ticks = b.tick - a.tick
    assert ticks / (b.wall - a.wall) >= 85.0  # still one snapshot per 10 ms tick
    assert 0.85 <= (b.sim_clock - a.sim_clock) / (b.wall - a.wall) <= 1.15
    assert b.steps - a.steps == 10 * ticks
    assert b.state.time - a.state.time == pytest.approx(b.sim_clock - a.sim_clock)
    np.testing.assert_array_equal(b.state.q, a.state.q)  # no physics stepped
    np.testing.assert_array_equal(b.state.force, a.state.force)
    assert b.mode == "idle"


def test_a_command_wakes_it_and_the_arm_follows_the_handle(sim):
    sim.reset()
    wait_for(lambda: _asleep(sim), bool, timeout=10)
    rest = sim.snapshot().state.tcp_position
    sim.set_scale(1.0)
    anchor = sim.grab(np.zeros(3))
    assert not _asleep(sim)
    sim.move(np.array([0.0, 0.0, 0.01]))  # 1 cm up
    moved = wait_for(
        lambda: sim.snapshot().state.tcp_position,
        lambda p: abs(p[2] - rest[2] - 0.01) < 1e-3,
        timeout=5,
    )
    assert not _asleep(sim)  # a held handle keeps the physics stepping
    sim.release()
    wait_for(lambda: _asleep(sim), bool, timeout=10)  # settled at the new place
    np.testing.assert_allclose(sim.snapshot().state.tcp_position, moved, atol=1e-3)
    np.testing.assert_allclose(sim.snapshot().state.target, anchor + [0.0, 0.0, 0.01], atol=1e-9)


def test_a_vibrating_fixture_keeps_it_awake(sim):
    sim.reset()
    wait_for(lambda: _asleep(sim), bool, timeout=10)
    vibration = Disturbance(kind="vibration", amplitude=0.002, frequency=2.0)
    sim.call(lambda: sim.cell.set_disturbance(vibration))
    offsets = []
    for _ in range(10):
        time.sleep(0.1)  # samples over a second of real time (the fixture's motion)
        assert not _asleep(sim)
        offsets.append(sim.snapshot().state.fixture_offset)
    assert np.ptp(offsets) > 1e-3  # the fixture moves: the physics steps
    sim.stop_disturbance()
    wait_for(lambda: _asleep(sim), bool, timeout=10)  # stopped at a zero crossing, settled
    assert sim.snapshot().state.fixture_offset == pytest.approx(0.0, abs=1e-4)
