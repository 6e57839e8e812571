"""Demonstrations know their frames: the jack pose they were taught at and their start pose;
the scripted demonstrator at other jack poses; ``demo synth`` with jack poses."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from sim import Cell, Demonstration, FixturePose, InvalidDemonstration
from sim.cell.fixture import aligned_rotation
from sim.cell.kinematics import R_DOWN, orientation_error
from sim.teaching.demonstration import ARRAY_FIELDS
from sim.teaching.demonstrator import synthesize, synthesize_many
from sim.teaching.haptic import HapticMapping
from sim.teaching.recorder import Recorder
from tests.support import Ran, run_main

POSES = [FixturePose.from_mm_deg(40.0, -30.0, 25.0), FixturePose.from_mm_deg(-50.0, 45.0, -30.0)]


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


@pytest.fixture(scope="module")
def posed_demos(cell: Cell) -> list[Demonstration]:
    return synthesize_many(2, seed=3, cell=cell, fixture_poses=POSES)


def test_a_recording_carries_the_jack_pose_and_its_start_pose(cell: Cell) -> None:
    pose = FixturePose.from_mm_deg(-20.0, 15.0, 10.0)
    cell.set_fixture_pose(pose)
    haptic = HapticMapping(cell)
    rec = Recorder(cell, haptic=haptic)
    rec.start()
    haptic.grab([0.0, 0.0, 0.0])
    for i in range(100):
        haptic.move([0.0, 0.0, -0.0001 * i])
        rec.advance(4)
    demo = rec.stop()
    assert demo.fixture_pose == pose
    np.testing.assert_array_equal(demo.start_position, demo.position[0])
    np.testing.assert_array_equal(demo.start_orientation, demo.orientation[0])
    frames = demo.frames()
    np.testing.assert_allclose(frames["jack"].origin, cell.jack_frame().origin, atol=1e-12)
    np.testing.assert_allclose(frames["jack"].rotation, cell.jack_frame().rotation, atol=1e-12)
    np.testing.assert_allclose(frames["start"].origin, cell.home_position, atol=1e-3)
    np.testing.assert_allclose(frames["start"].rotation, R_DOWN, atol=2e-3)  # home holds R_DOWN
    # The file keeps them exactly; so does the metadata round trip the store uses.
    back = Demonstration.from_npz_bytes(demo.to_npz_bytes())
    assert back.fixture_pose == pose
    np.testing.assert_array_equal(back.start_orientation, demo.start_orientation)
    again = Demonstration.from_arrays(demo.arrays(), json.loads(json.dumps(demo.metadata())))
    assert again.fixture_pose == pose and again.metadata() == demo.metadata()


def test_old_arrays_without_frames_read_as_the_default_pose(cell: Cell) -> None:
    cell.set_fixture_pose(FixturePose())
    rec = Recorder(cell)
    rec.start()
    rec.advance(200)
    arrays = rec.stop().arrays()
    old = Demonstration.from_arrays(arrays, {"rate": 100.0, "source": "import"})
    assert old.fixture_pose == FixturePose()
    np.testing.assert_array_equal(old.start_position, arrays["position"][0])
    for bad, match in [
        ({"fixture_pose": {"x": 0.2}}, "60 mm"),
        ({"fixture_pose": {"z": 0.0}}, "keys"),
        ({"start_position": [0.0, 1.0]}, "start_position"),
        ({"start_orientation": [1.0, 0.0, float("nan"), 0.0]}, "finite"),
    ]:
        with pytest.raises(InvalidDemonstration, match=match):
            Demonstration.from_arrays(arrays, {"rate": 100.0, **bad})
    assert set(ARRAY_FIELDS) == set(arrays)  # the per-sample arrays did not change


def test_scripted_demonstrations_at_moved_jacks_succeed_in_the_jack_frame(
    cell: Cell, posed_demos: list[Demonstration]
) -> None:
    g = cell.geometry
    for demo, pose in zip(posed_demos, POSES, strict=True):
        assert demo.success and demo.complete and demo.meta["retries"] == 0, pose
        assert demo.fixture_pose == pose
        assert demo.depth[-1] >= g.depth - 0.001 and demo.latch[-1] == 1.0
        frame = demo.jack_frame()
        local = (demo.position - frame.origin) @ frame.rotation  # rows in the jack frame
        assert np.abs(local[-1, :2]).max() < 5e-4  # on the jack's axis, at full depth
        assert local[-1, 2] == pytest.approx(-demo.depth[-1], abs=1e-9)
        # The start is home (it does not move with the jack), the end is aligned with it.
        np.testing.assert_allclose(demo.start_position, cell.home_position, atol=1e-3)
        end = np.empty(9)
        mujoco.mju_quat2Mat(end, demo.orientation[-1])
        err = orientation_error(end.reshape(3, 3), aligned_rotation(pose))
        assert math.degrees(float(np.linalg.norm(err))) < 1.0
        # In the jack's frame the approach ends above the mouth: the last free-motion
        # samples are within a few mm of the axis.
        above = (demo.depth == 0.0) & (local[:, 2] > 0.001) & (local[:, 2] < 0.006)
        assert above.any() and np.abs(local[above, :2]).max() < 0.004


def test_the_same_seed_at_two_poses_is_the_same_skill_in_two_frames(
    cell: Cell, posed_demos: list[Demonstration]
) -> None:
    """Same seed, two poses: the plan (timing, speeds) is the same; in each jack's frame the
    insertion (the last 3 s) runs along the same path within the hand's noise."""
    other = synthesize(cell, 3, fixture_pose=POSES[1])
    assert other.meta["plan"] == posed_demos[0].meta["plan"]
    paths = []
    for demo in (posed_demos[0], other):
        f = demo.jack_frame()
        local = (demo.position - f.origin) @ f.rotation
        paths.append(local[-300:])
    assert np.abs(paths[0][:, 2] - paths[1][:, 2]).max() < 0.002
    assert np.abs(paths[0][:, :2] - paths[1][:, :2]).max() < 0.002


def test_default_pose_demonstrations_are_unchanged_in_form(cell: Cell) -> None:
    cell.set_fixture_pose(FixturePose())
    demo = synthesize(cell, 0)
    assert demo.fixture_pose == FixturePose()
    assert demo.metadata()["fixture_pose"] == {"x": 0.0, "y": 0.0, "yaw": 0.0}


def _synth(tmp: Path, *extra: str) -> Ran:
    return run_main("demo", "synth", "--out", str(tmp), "--json", *extra)


def test_cli_fixture_poses_and_random_poses(tmp_path: Path) -> None:
    out = tmp_path / "listed"
    ran = _synth(out, "--count", "3", "--seed", "1", "--fixture-poses", "40,-30,25; -50,45,-30")
    assert ran.returncode == 0, ran.stderr
    report = json.loads(ran.stdout)
    got = [r["fixture_pose"] for r in report["demonstrations"]]
    assert got == [
        {"x_mm": 40.0, "y_mm": -30.0, "yaw_deg": 25.0},
        {"x_mm": -50.0, "y_mm": 45.0, "yaw_deg": -30.0},
        {"x_mm": 40.0, "y_mm": -30.0, "yaw_deg": 25.0},  # cycled
    ]
    assert report["all_success"]
    demo = Demonstration.load(out / "demo_001.npz")
    assert demo.fixture_pose.y_mm == pytest.approx(45.0) and demo.success
    index = json.loads((out / "index.json").read_text())
    assert index["demonstrations"][0]["fixture_pose"]["yaw"] == pytest.approx(math.radians(25))

    rnd = tmp_path / "random"
    ran = _synth(rnd, "--count", "2", "--seed", "5", "--random-poses", "2")
    assert ran.returncode == 0, ran.stderr
    first = json.loads(ran.stdout)["demonstrations"]
    again = _synth(tmp_path / "again", "--count", "2", "--seed", "5", "--random-poses", "2")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["demonstrations"] == first  # seeded
    for row in first:
        p = row["fixture_pose"]
        assert abs(p["x_mm"]) <= 30 and abs(p["y_mm"]) <= 30 and abs(p["yaw_deg"]) <= 15
        assert row["success"]
    assert first[0]["fixture_pose"] != first[1]["fixture_pose"]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--fixture-poses", "70,0,0"], "+-60 mm"),
        (["--fixture-poses", "0,0,45"], "+-30 deg"),
        (["--fixture-poses", "1,2"], "three numbers"),
        (["--fixture-poses", "a,b,c;1,2,3"], "entry 1"),
        (["--fixture-poses", ";"], "at least one"),
        (["--random-poses", "0"], "--random-poses"),
        (["--random-poses", "3", "--random-range-mm", "80"], "60] mm"),
        (["--random-poses", "2", "--fixture-poses", "0,0,0"], "not both"),
    ],
)
def test_cli_bad_poses_exit_2_with_one_line(tmp_path: Path, args: list[str], match: str) -> None:
    ran = _synth(tmp_path / "bad", "--count", "1", *args)
    assert ran.returncode == 2
    err = ran.stderr.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    assert not (tmp_path / "bad").exists()  # refused before anything was written
