"""Haptic mapping (hold + scale * delta, clutching, bad input) and force feedback signals."""

from __future__ import annotations

import numpy as np
import pytest

from sim import Cell, InvalidParameter
from sim.cell.fixture import yaw_matrix
from sim.cell.kinematics import R_DOWN
from sim.teaching.feedback import FeedbackThresholds, force_feedback, force_level, force_levels
from sim.teaching.haptic import SCALE_RANGE, HandleNotHeld, HapticConfig, HapticMapping


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


def _drag(
    haptic: HapticMapping, cell: Cell, start: np.ndarray, end: np.ndarray, seconds: float = 0.5
) -> float:
    """Move the handle smoothly from ``start`` to ``end``; returns the largest TCP lag [m]."""
    n = round(seconds / 0.002)
    lag = 0.0
    for s in np.linspace(0.0, 1.0, n + 1)[1:]:
        haptic.move(start + (0.5 - 0.5 * np.cos(np.pi * s)) * (end - start))
        cell.advance(2)
        lag = max(lag, force_feedback(cell.state()).stretch_length)
    return lag


def test_scale_one_tenth_maps_10_cm_of_handle_to_1_cm_of_target(cell: Cell) -> None:
    s0 = cell.reset()
    haptic = HapticMapping(cell, HapticConfig(scale=0.1))
    h0 = np.array([0.3, -1.0, 2.0])  # the handle's origin is arbitrary
    haptic.grab(h0)
    lag = _drag(haptic, cell, h0, h0 + [0.10, 0.0, 0.0])
    np.testing.assert_allclose(cell.target, s0.target + [0.01, 0.0, 0.0], atol=1e-12)
    # The TCP follows through the compliant controller: while moving it lags by about
    # v D / K (peak handle-mapped speed pi/2 * 1 cm / 0.5 s, K = 800 N/m, D = 2 sqrt(2.5 K)),
    # then it arrives.
    v_max, k = np.pi / 2 * 0.01 / 0.5, 800.0
    assert 0.3 * v_max * 2 * np.sqrt(2.5 * k) / k < lag < 1.5 * v_max * 2 * np.sqrt(2.5 * k) / k
    s = cell.step(1500)
    assert np.linalg.norm(s.tcp_position - cell.target) < 2e-4


def test_clutching_accumulates_target_motion(cell: Cell) -> None:
    s0 = cell.reset()
    haptic = HapticMapping(cell, HapticConfig(scale=0.1))
    h0 = np.zeros(3)
    haptic.grab(h0)
    _drag(haptic, cell, h0, h0 + [0.0, 0.05, 0.0])
    assert haptic.release()
    held_target = cell.target
    # While released the hand goes back; moves are refused and the robot holds.
    with pytest.raises(HandleNotHeld, match="grab"):
        haptic.move(h0 + [0.0, 0.02, 0.0])
    np.testing.assert_array_equal(cell.target, held_target)
    haptic.grab(h0)  # re-anchor at the hand's new (old) place
    _drag(haptic, cell, h0, h0 + [0.0, 0.05, 0.0])
    np.testing.assert_allclose(cell.target, s0.target + [0.0, 0.01, 0.0], atol=1e-12)
    s = cell.step(1500)
    np.testing.assert_allclose(s.tcp_position, s0.tcp_position + [0.0, 0.01, 0.0], atol=3e-4)


def test_move_while_released_never_moves_the_robot(cell: Cell) -> None:
    cell.reset()
    haptic = HapticMapping(cell)
    before = cell.target
    with pytest.raises(HandleNotHeld):
        haptic.move([0.1, 0.1, 0.1])
    assert not haptic.held and not haptic.release()
    np.testing.assert_array_equal(cell.target, before)


def test_scale_is_validated_live_and_changes_without_a_jump(cell: Cell) -> None:
    cell.reset()
    haptic = HapticMapping(cell, HapticConfig(scale=1.0))
    haptic.grab([0.0, 0.0, 0.0])
    haptic.move([0.0, 0.0, -0.01])
    for bad in (0.01, 5.5, -1.0, float("nan"), "fast", None):
        with pytest.raises(InvalidParameter, match=r"\[0.05, 5.0\]|number"):
            haptic.set_scale(bad)
        assert haptic.scale == 1.0
    before = cell.target
    haptic.set_scale(SCALE_RANGE[0])  # re-anchors at the current handle and target
    np.testing.assert_array_equal(cell.target, before)
    haptic.move([0.0, 0.0, -0.01])
    np.testing.assert_array_equal(cell.target, before)
    haptic.move([0.0, 0.0, -0.03])
    np.testing.assert_allclose(cell.target, before + [0.0, 0.0, -0.001], atol=1e-12)
    with pytest.raises(InvalidParameter, match="scale"):
        HapticConfig(scale=10.0)
    with pytest.raises(InvalidParameter, match="clip"):
        HapticConfig(workspace="wrap")  # type: ignore[arg-type]


def test_bad_handle_poses_are_refused_and_leave_the_target(cell: Cell) -> None:
    cell.reset()
    haptic = HapticMapping(cell)
    with pytest.raises(InvalidParameter, match="finite"):
        haptic.grab([0.0, float("nan"), 0.0])
    assert not haptic.held
    haptic.grab([0.0, 0.0, 0.0])
    before = cell.target
    for bad in ([float("nan"), 0, 0], [0, float("inf"), 0], [0, 0], "here", [[0, 0, 0]]):
        with pytest.raises(InvalidParameter, match="handle"):
            haptic.move(bad)
    np.testing.assert_array_equal(cell.target, before)
    haptic.move([0.001, 0.0, 0.0])  # still usable
    np.testing.assert_allclose(cell.target, before + [0.001, 0.0, 0.0])


def test_targets_outside_the_workspace_are_clipped_or_refused(cell: Cell) -> None:
    cell.reset()
    lo, hi = Cell.WORKSPACE
    clip = HapticMapping(cell)
    clip.grab([0.0, 0.0, 0.0])
    target = clip.move([0.0, 0.0, 1.0])  # 1 m up: beyond the box's top
    assert clip.clipped and target[2] == hi[2]
    assert np.all(target >= lo) and np.all(target <= hi)
    clip.move([0.0, 0.0, 0.0])
    assert not clip.clipped
    cell.reset()
    refuse = HapticMapping(cell, HapticConfig(workspace="refuse"))
    refuse.grab([0.0, 0.0, 0.0])
    before = cell.target
    with pytest.raises(InvalidParameter, match="outside the workspace"):
        refuse.move([0.0, 0.0, 1.0])
    np.testing.assert_array_equal(cell.target, before)


def test_feedback_levels_and_spring_stretch(cell: Cell) -> None:
    s = cell.reset()
    fb = force_feedback(s)
    assert fb.level == "ok" and fb.magnitude < 0.05 and fb.stretch_length < 1e-6
    # Press the plug onto the plate beside the jack: the target leads and the force grows.
    g = cell.geometry
    beside = cell.mouth_position() + [g.plug_width + g.chamfer + 0.006, 0.0, 0.004]
    haptic = HapticMapping(cell)
    haptic.grab([0.0, 0.0, 0.0])
    start = cell.target
    for s_ in np.linspace(0.0, 1.0, 500):  # handle and target start together (scale 1)
        haptic.move(s_ * (beside - start))
        cell.advance(4)
    cell.advance(500)
    assert force_feedback(cell.state()).magnitude < 0.05
    for depth in np.linspace(0.0, 0.012, 600):  # ends 9.5 mm below the plate's surface
        haptic.move(beside - start + [0.0, 0.0, -depth])
        cell.advance(4)
    th = FeedbackThresholds(caution=2.0, limit=5.0)
    fb = force_feedback(cell.step(800), th)
    assert fb.force[2] > 0 and fb.level == "limit" and fb.warning and fb.fraction > 1.0
    assert force_feedback(cell.state()).level == "caution"  # default thresholds 5 N, 15 N
    np.testing.assert_allclose(fb.magnitude, 800.0 * fb.stretch_length, rtol=0.1)
    assert fb.stretch[2] < -0.005
    assert set(fb.as_dict()) >= {"force", "magnitude", "level", "stretch", "stretch_length"}
    th = FeedbackThresholds(caution=2.0, limit=3.0)
    assert [force_level(m, th) for m in (1.9, 2.0, 3.0)] == ["ok", "caution", "limit"]
    assert force_levels(np.array([[0, 0, 1.0], [0, 4.9, 0], [15.0, 0, 0]])).tolist() == [0, 0, 2]
    for bad in ({"caution": 5.0, "limit": 5.0}, {"caution": -1.0}, {"limit": float("nan")}):
        with pytest.raises(InvalidParameter, match="caution < limit"):
            FeedbackThresholds(**bad)


def test_handle_orientation_turns_the_target_unscaled_and_clutched(cell: Cell) -> None:
    cell.reset()
    haptic = HapticMapping(cell, HapticConfig(scale=0.2))
    haptic.grab([0.0, 0.0, 0.0], yaw_matrix(0.3))  # the handle starts turned: only deltas count
    haptic.move([0.0, 0.0, 0.0], yaw_matrix(0.3 + np.radians(20.0)))
    np.testing.assert_allclose(cell.target_rotation, yaw_matrix(np.radians(20.0)) @ R_DOWN)
    haptic.move([0.01, 0.0, 0.0])  # no orientation: the orientation target stays
    np.testing.assert_allclose(cell.target_rotation, yaw_matrix(np.radians(20.0)) @ R_DOWN)
    haptic.release()
    haptic.grab([0.0, 0.0, 0.0])  # re-grab with the hand turned back (identity)
    q = np.array([np.cos(np.radians(5.0)), 0.0, 0.0, np.sin(np.radians(5.0))])  # 10 deg, wxyz
    haptic.move([0.0, 0.0, 0.0], q)
    np.testing.assert_allclose(
        cell.target_rotation, yaw_matrix(np.radians(30.0)) @ R_DOWN, atol=1e-12
    )
    before = cell.target_rotation
    with pytest.raises(InvalidParameter, match="handle orientation"):
        haptic.move([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(cell.target_rotation, before)
    s = cell.step(2000)  # the TCP follows the turned target
    r = cell.data.site_xmat[cell.tcp_site].reshape(3, 3)
    assert np.abs(r - before).max() < 0.01 and np.all(np.isfinite(s.q))
