"""The RJ45 cell: sensor compensation, impedance accuracy, insertion, disturbances, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sim import Cell, Disturbance, ImpedanceGains, InvalidParameter, straight_insertion


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


def test_free_space_rest_reads_zero_and_holds_pose(cell: Cell) -> None:
    s0 = cell.reset()
    assert np.linalg.norm(s0.force) < 0.05
    s = cell.step(10_000)  # 10 s of sim time
    assert s.time == pytest.approx(10.0, abs=1e-6)
    assert np.linalg.norm(s.force) < 0.05
    drift = np.linalg.norm(s.tcp_position - s0.tcp_position)
    assert drift < 0.5e-3


def test_force_equals_stiffness_times_depth_on_rigid_stop(cell: Cell) -> None:
    """Press on the flat top plate beside the jack: |F| = K d within 5%."""
    cell.reset()
    k = 600.0
    cell.set_gains(ImpedanceGains(stiffness=(k, k, k)))
    g = cell.geometry
    mouth = cell.mouth_position()
    # A point on the top plate: outside the chamfer along X.
    x_off = g.plug_width / 2 + g.clearance + g.chamfer + 0.006 + g.plug_width / 2
    surface_z = mouth[2] + g.chamfer
    above = mouth + [x_off, 0.0, g.chamfer + 0.003]
    cell.set_target(above)
    cell.step(1500)
    d = 0.005
    for frac in np.linspace(0, 1, 800):
        cell.set_target(above + [0, 0, -frac * (0.003 + d)])
        cell.advance(1)
    s = cell.step(3000)
    assert s.tcp_position[2] == pytest.approx(surface_z, abs=1e-4)  # resting on the plate
    assert s.force[2] == pytest.approx(k * d, rel=0.05)
    assert abs(s.force[0]) < 0.05 * k * d and abs(s.force[1]) < 0.05 * k * d


def test_insertion_from_1mm_misalignment_succeeds_with_latch_peak(cell: Cell) -> None:
    tr = straight_insertion(cell, offset=(0.001, 0.0))
    assert tr.success and tr.latch_seen
    assert tr.final_depth >= cell.geometry.depth - 1e-3
    assert tr.peak_force < 20.0
    # The latch: the push force rises while the tab is pressed in...
    mag = np.linalg.norm(tr.force, axis=1)
    pressed = (tr.depth > 0.006) & (tr.depth < cell.geometry.latch_depth - 0.001)
    free_slide = (tr.depth > 0.0005) & (tr.depth < 0.003)
    assert mag[pressed].mean() > 1.5 * max(mag[free_slide].mean(), 0.2)
    # ...then the tab snaps out behind the lip (the click) within a few ms,
    # and the force drops while the plug moves on to the floor.
    rest = tr.latch_angle[0]
    first_pressed = int(np.argmax(tr.latch_angle < 0.5 * rest))
    click = first_pressed + int(np.argmax(tr.latch_angle[first_pressed:] > 0.6 * rest))
    assert click > first_pressed
    assert tr.latch_angle[click + 15] > 0.8 * rest
    assert mag[click - 3 : click + 10].min() < 0.4 * mag[pressed].mean()


def test_insertion_from_3mm_misalignment_fails_safely(cell: Cell) -> None:
    tr = straight_insertion(cell, offset=(0.0, 0.003))
    assert not tr.success
    assert np.all(np.isfinite(tr.force))
    assert tr.final_depth == 0.0
    # Bounded: the force is what the spring stretch explains, no explosion.
    assert tr.peak_force < 30.0


def test_vibration_moves_the_jack_with_the_right_amplitude_and_period(cell: Cell) -> None:
    cell.reset()
    cell.set_disturbance(Disturbance(kind="vibration", amplitude=0.001, frequency=1.0))
    ys, ts = [], []
    for _ in range(3000):
        s = cell.step(1)
        ys.append(s.fixture_offset)
        ts.append(s.time)
    y, t = np.array(ys[500:]), np.array(ts[500:])
    amp = (y.max() - y.min()) / 2
    assert amp == pytest.approx(0.001, rel=0.05)
    # Period from the dominant frequency of the trace.
    spec = np.abs(np.fft.rfft(y - y.mean(), n=1 << 16))
    freqs = np.fft.rfftfreq(1 << 16, d=t[1] - t[0])
    assert freqs[np.argmax(spec)] == pytest.approx(1.0, rel=0.05)
    # The jack's mouth moves with the fixture.
    assert cell.mouth_position()[1] == pytest.approx(y[-1], abs=1e-9)


def test_step_shift_moves_the_jack(cell: Cell) -> None:
    cell.reset()
    cell.set_disturbance(Disturbance(kind="shift", shift=0.002, onset=0.1))
    s = cell.step(100)
    assert abs(s.fixture_offset) < 1e-6
    s = cell.step(400)
    assert s.fixture_offset == pytest.approx(0.002, abs=2e-5)


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (lambda c: c.set_target([np.nan, 0, 0.1]), "finite"),
        (lambda c: c.set_target([0.5, 0.0]), "3 numbers"),
        (lambda c: c.set_target([5.0, 0.0, 0.1]), "workspace"),
        (lambda c: c.set_disturbance(Disturbance(kind="earthquake")), "allowed"),  # type: ignore[arg-type]
        (lambda c: c.set_gains(ImpedanceGains(stiffness=(-1.0, 800, 800))), r"\[0.0, 5000.0\]"),
        (
            lambda c: c.set_disturbance(Disturbance(kind="vibration", amplitude=0.02, frequency=1)),
            r"\(0, 5\] mm",
        ),
        (
            lambda c: c.set_disturbance(
                Disturbance(kind="vibration", amplitude=0.001, frequency=50)
            ),
            r"\(0, 5\] Hz",
        ),
        (lambda c: c.set_disturbance(Disturbance(kind="shift", shift=0.5)), "mm"),
    ],
)
def test_bad_input_raises_clear_error_and_leaves_cell_usable(cell: Cell, action, match) -> None:
    cell.reset()
    before = cell.target
    with pytest.raises(InvalidParameter, match=match):
        action(cell)
    assert np.array_equal(cell.target, before)
    s = cell.step(50)
    assert np.all(np.isfinite(s.tcp_position))
    assert np.linalg.norm(s.tcp_position - before) < 1e-3
