"""The movable jack: pose range, frames that follow it, the slide along the jack's own
axis, depth and latch in the jack's frame, orientation targets, the dry run at a pose."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim import (
    Cell,
    CellConfig,
    CellGeometry,
    Disturbance,
    FixturePose,
    InvalidParameter,
    Reference,
    straight_insertion,
)
from sim.cell.fixture import aligned_rotation, random_fixture_poses, yaw_matrix
from sim.cell.kinematics import R_DOWN, orientation_error
from sim.execution.forcefield import ForceField


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


def _site(cell: Cell, name: str) -> np.ndarray:
    return cell.data.site_xpos[cell.model.site(name).id].copy()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"x": 0.061}, r"\+-60 mm"),
        ({"y": -0.0605}, r"\+-60 mm"),
        ({"yaw": math.radians(30.5)}, r"\+-30 deg"),
        ({"x": float("nan")}, "finite"),
        ({"yaw": "10"}, "number"),
    ],
)
def test_poses_out_of_range_are_refused_with_the_range(cell: Cell, kwargs, match) -> None:
    cell.set_fixture_pose(FixturePose(x=0.01))
    with pytest.raises(InvalidParameter, match=match):
        cell.set_fixture_pose(FixturePose(**kwargs))
    assert cell.fixture_pose == FixturePose(x=0.01)  # the jack did not move
    # The edges' units: exactly 60 mm and 30 deg are allowed, a hair more is not.
    FixturePose.from_mm_deg(60.0, -60.0, -30.0)
    with pytest.raises(InvalidParameter, match="allowed"):
        FixturePose.from_mm_deg(0.0, 60.01, 0.0)
    with pytest.raises(InvalidParameter):
        cell.set_fixture_pose((0.0, 0.0, 0.0))  # type: ignore[arg-type]


@pytest.mark.parametrize("pose_mm_deg", [(40.0, -30.0, 25.0), (-50.0, 45.0, -30.0), (0, 0, 0)])
def test_mouth_and_jack_frame_follow_the_pose(cell: Cell, pose_mm_deg) -> None:
    pose = FixturePose.from_mm_deg(*pose_mm_deg)
    state = cell.set_fixture_pose(pose)
    g = cell.geometry
    expected = np.array([g.jack_xy[0] + pose.x, g.jack_xy[1] + pose.y, g.mouth_height])
    frame = cell.jack_frame()
    np.testing.assert_allclose(frame.origin, expected, atol=1e-12)
    np.testing.assert_allclose(cell.mouth_position(), expected, atol=1e-12)
    # MuJoCo's own view of the moved body: the mouth site and the fixture's rotation.
    np.testing.assert_allclose(_site(cell, "jack_mouth"), expected, atol=1e-9)
    xmat = cell.data.xmat[cell.model.body("fixture").id].reshape(3, 3)
    np.testing.assert_allclose(xmat, frame.rotation, atol=1e-9)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    np.testing.assert_allclose(frame.rotation[:, 1], [-s, c, 0.0], atol=1e-12)
    np.testing.assert_allclose(cell.jack_axis, [-s, c, 0.0], atol=1e-12)
    # Reset keeps the pose; the arm goes home (which does not move with the jack).
    assert state.fixture_offset == 0.0 and state.depth == 0.0
    again = cell.reset()
    assert cell.fixture_pose == pose
    np.testing.assert_allclose(again.tcp_position, cell.home_position, atol=1e-3)
    np.testing.assert_allclose(cell.jack_frame().origin, expected, atol=1e-12)


def test_vibration_and_shift_act_along_the_rotated_jack_axis(cell: Cell) -> None:
    pose = FixturePose.from_mm_deg(-20.0, 30.0, 25.0)
    cell.set_fixture_pose(pose)
    cell.set_disturbance(Disturbance(kind="vibration", amplitude=0.001, frequency=1.0))
    home = _site(cell, "jack_mouth")
    disp, offsets = [], []
    for _ in range(2000):
        # MuJoCo's site positions after a step are those at the step's start.
        mouth, offset = cell.mouth_position(), cell.state().fixture_offset
        cell.step(1)
        disp.append(_site(cell, "jack_mouth") - home)
        offsets.append(offset)
        np.testing.assert_allclose(mouth, disp[-1] + home, atol=1e-9)
    d = np.array(disp[300:])
    _, sv, vt = np.linalg.svd(d - d.mean(axis=0), full_matrices=False)
    direction = vt[0] * np.sign(vt[0] @ cell.jack_axis)
    assert sv[1] < 1e-3 * sv[0]  # a straight line
    angle = math.degrees(math.acos(min(1.0, float(direction @ yaw_matrix(pose.yaw)[:, 1]))))
    assert angle < 0.2, angle
    assert (np.abs(d @ direction).max()) == pytest.approx(0.001, rel=0.05)
    np.testing.assert_allclose(d @ direction, np.array(offsets[300:]), atol=2e-6)
    cell.reset()
    cell.set_disturbance(Disturbance(kind="shift", shift=0.003, onset=0.05))
    cell.step(600)
    np.testing.assert_allclose(
        _site(cell, "jack_mouth") - home, 0.003 * yaw_matrix(pose.yaw)[:, 1], atol=5e-5
    )


@pytest.mark.parametrize("pose_mm_deg", [(40.0, -30.0, 25.0), (-50.0, 45.0, -30.0)])
def test_scripted_insertion_into_a_moved_yawed_jack_succeeds(cell: Cell, pose_mm_deg) -> None:
    pose = FixturePose.from_mm_deg(*pose_mm_deg)
    cell.set_fixture_pose(pose)
    tr = straight_insertion(cell)
    assert tr.success and tr.latch_seen
    assert tr.final_depth >= cell.geometry.depth - 1e-3
    assert tr.peak_force < 20.0
    s = cell.state()
    err = orientation_error(s_rot(cell), aligned_rotation(pose))
    assert math.degrees(float(np.linalg.norm(err))) < 1.0
    # Depth is measured in the jack's frame: the tip's height below the mouth, and
    # the tip sits on the jack's axis.
    local = cell.jack_frame().rotation.T @ (s.tcp_position - cell.mouth_position())
    assert np.abs(local[:2]).max() < 5e-4
    assert s.depth == pytest.approx(-local[2], abs=1e-12)


def s_rot(cell: Cell) -> np.ndarray:
    return cell.data.site_xmat[cell.tcp_site].reshape(3, 3).copy()


def test_a_plug_held_at_the_default_yaw_does_not_enter_a_yawed_jack(cell: Cell) -> None:
    """The orientation matters: the same descent with the orientation left at R_DOWN."""
    cell.set_fixture_pose(FixturePose.from_mm_deg(0.0, 0.0, 25.0))
    mouth = cell.mouth_position()
    cell.set_target(mouth + [0.0, 0.0, 0.004])
    cell.advance(1500)
    for z in np.linspace(0.004, -0.018, 4000):
        cell.set_target(mouth + [0.0, 0.0, z])
        cell.advance(1)
    s = cell.step(300)
    assert not s.success and s.depth < 0.002
    np.testing.assert_allclose(cell.target_rotation, R_DOWN)


def test_orientation_targets_are_tracked_and_bad_ones_refused(cell: Cell) -> None:
    cell.set_fixture_pose(FixturePose())
    home = cell.target
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, (yaw_matrix(math.radians(20.0)) @ R_DOWN).ravel())
    cell.set_target(home, q)
    cell.step(2000)
    err = orientation_error(s_rot(cell), yaw_matrix(math.radians(20.0)) @ R_DOWN)
    assert math.degrees(float(np.linalg.norm(err))) < 0.3
    np.testing.assert_allclose(cell.target_orientation, q, atol=1e-9)
    # Without an orientation, the orientation target stays.
    cell.set_target(home + [0.0, 0.0, -0.01])
    np.testing.assert_allclose(cell.target_orientation, q, atol=1e-9)
    before, r_before = cell.target, cell.target_rotation
    for bad, match in [
        ([1.0, 0.0, 0.0, 0.5], "norm 1"),
        ([1.0, 0.0, 0.0, 0.0], "tilts the plug 180.0 deg"),  # plug pointing up
        (np.eye(3) * 2.0, "rotation"),
        ([0.0, 1.0], "quaternion"),
    ]:
        with pytest.raises(InvalidParameter, match=match):
            cell.set_target(home, bad)
        np.testing.assert_array_equal(cell.target, before)
        np.testing.assert_array_equal(cell.target_rotation, r_before)
    # reset() returns to R_DOWN.
    cell.reset()
    np.testing.assert_array_equal(cell.target_rotation, R_DOWN)


def test_random_poses_are_seeded_and_in_range() -> None:
    a = random_fixture_poses(50, 7)
    assert a == random_fixture_poses(50, 7) and a != random_fixture_poses(50, 8)
    xy = np.array([[p.x, p.y] for p in a])
    yaw = np.array([p.yaw for p in a])
    assert np.abs(xy).max() <= 0.03 and np.abs(yaw).max() <= math.radians(15)
    assert np.abs(xy).max() > 0.02 and np.abs(yaw).max() > math.radians(10)
    with pytest.raises(InvalidParameter, match=r"\[0, 60\] mm"):
        random_fixture_poses(3, 0, xy=0.07)


def test_the_full_range_is_reachable_with_the_plug_mounted_half_a_turn() -> None:
    """With ``plug_mount_yaw = pi`` joint 7 is centred: the far corner at -30 deg works."""
    cell = Cell(CellConfig(geometry=CellGeometry(plug_mount_yaw=math.pi)))
    cell.set_fixture_pose(FixturePose.from_mm_deg(-60.0, 60.0, -30.0))
    tr = straight_insertion(cell)
    assert tr.success and tr.latch_seen
    assert abs(cell.state().q[6]) < 2.5  # well inside joint 7's +-2.90 rad


def _line_reference(top: np.ndarray, depth: float) -> Reference:
    """A straight descent (m, 3) from ``top`` down to ``depth`` below it, 2 s, tight tube."""
    t = np.linspace(0.0, 2.0, 2001)
    pos = np.repeat(top[None], t.size, axis=0)
    pos[:, 2] -= depth * t / t[-1]
    cov = np.repeat((1e-8 * np.eye(3))[None], t.size, axis=0)
    return Reference(
        t=t, position=pos, position_cov=cov, force=np.zeros((t.size, 3)), force_cov=cov.copy()
    )


def test_dry_run_reads_the_fixture_where_it_stands(cell: Cell) -> None:
    pose = FixturePose.from_mm_deg(12.0, -8.0, 25.0)  # near enough to land on the top plate
    cell.set_fixture_pose(pose)
    ref = _line_reference(cell.mouth_position() + [0.0, 0.0, 0.01], 0.01 + 0.014)
    dry = ForceField(cell, ref).dry_run()  # safe only with the plug turned like the jack
    assert dry.safe, dry.reasons
    # The same descent with the jack back at the default pose lands on its top plate.
    cell.set_fixture_pose(FixturePose())
    moved = ForceField(cell, ref).dry_run()
    assert not moved.safe and "penetrate" in moved.reasons[0]
