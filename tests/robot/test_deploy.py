"""``deploy`` against franky-sim with the task's fixture (tests/robot/franky_cell.py): a skill
exported from the sample session's model (six scripted demonstrations, seed 0, learned with
the defaults) executes through franky's Cartesian impedance tracker.

One franky-sim process for the module; each run resets the arm first. The jack stands at
x = 500 mm, yaw 180 deg in the robot's base frame (the FR3's wrist then needs no turn).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from app.services.deploy import DeployInterrupted, deploy
from app.skill_io import export_skill, save_skill
from app.store import Store
from sim import Cell, CellConfig
from tests.support import run_main

HOST = "127.0.0.93"
JACK = "500,0,100,180"  # mm, deg: the mouth's centre (the cell's jack at its default pose)
ROOT = Path(__file__).resolve().parents[2]


class Harness:
    def __init__(self) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tests.robot.franky_cell", HOST, "500", "0", "180"],
            cwd=ROOT,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout is not None and self.proc.stdout.readline().strip() == "ready"

    def say(self, line: str) -> str:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return self.proc.stdout.readline().strip()

    def close(self) -> None:
        self.say("quit") if self.proc.poll() is None else None
        self.proc.wait(10)


@pytest.fixture(scope="module")
def robot():
    h = Harness()
    yield h
    h.close()


@pytest.fixture(scope="module")
def skill_file(learned_model, tmp_path_factory):
    skill = export_skill(learned_model, Cell(CellConfig()))
    return str(save_skill(skill, tmp_path_factory.mktemp("skill") / "skill.npz"))


def _deploy(robot, skill_file, tmp_path, *, vibrate=None, pose=JACK):
    assert robot.say("reset") == "ok"
    if vibrate is not None:
        robot.say(f"vibrate {vibrate[0]} {vibrate[1]}")
    with Store.open(tmp_path / "data") as store:
        out = deploy(skill_file, HOST, pose, store=store)
        info = store.runs.get(out["run_id"])
    return out, info, robot.say("status")


def test_full_depth_within_the_force_limit(robot, skill_file, tmp_path):
    out, info, status = _deploy(robot, skill_file, tmp_path)
    s = out["summary"]
    assert out["outcome"] == "success", s["events"]
    assert s["final_depth_m"] >= 0.014 and s["peak_force_n"] <= 25.0
    assert info["params"]["source"] == "robot" and info["status"] == "succeeded"
    loop = s["loop"]
    print(
        f"\nloop {loop['rate_hz']:.0f} Hz (wall {loop['wall_rate_hz']:.0f} Hz), "
        f"p95 tracking {loop['tracking_p95_mm']:.2f} mm, "
        f"peak {s['peak_force_n']:.1f} N, harness {status}"
    )
    assert loop["rate_hz"] >= 500.0


def test_vibration_1mm_succeeds_2mm_stops(robot, skill_file, tmp_path):
    out, _, status = _deploy(robot, skill_file, tmp_path, vibrate=(1.0, 1.0))
    s = out["summary"]
    print(f"\n1 mm at 1 Hz: {out['outcome']}, peak {s['peak_force_n']:.1f} N, harness {status}")
    assert out["outcome"] == "success", s["events"]
    assert s["peak_force_n"] <= 25.0
    out, info, status = _deploy(robot, skill_file, tmp_path / "b", vibrate=(2.0, 1.0))
    s = out["summary"]
    stop = [e["reason"] for e in s["events"] if e["kind"] == "stop"]
    print(f"2 mm at 1 Hz: {out['outcome']} {stop}, peak {s['peak_force_n']:.1f} N, {status}")
    assert out["outcome"] == "stopped", s["events"]
    assert s["stop_kind"] == "amplitude" and info["status"] == "stopped"
    assert s["peak_force_n"] <= 25.0


def test_jack_4mm_off_ends_without_harm(robot, skill_file, tmp_path):
    out, _, status = _deploy(robot, skill_file, tmp_path, pose="504,0,100,180")
    s = out["summary"]
    print(
        f"\n4 mm off: {out['outcome']} ({s.get('stop_kind')}), peak {s['peak_force_n']:.1f} N, "
        f"harness {status}"
    )
    assert out["outcome"] in ("stopped", "failed")
    assert out["outcome"] == "stopped" or s["peak_force_n"] <= 25.0


def test_no_robot_fails_fast_with_one_line(skill_file):
    t0 = time.monotonic()
    code, _, err = run_main(
        "deploy", "--skill", skill_file, "--robot", "127.0.0.94", "--jack-pose", JACK, "--dry-run"
    )
    err = err.strip()
    assert code == 2 and time.monotonic() - t0 < 5.0
    assert len(err.splitlines()) == 1 and "no robot answers at 127.0.0.94" in err


def test_a_dry_run_only_moves_to_the_approach_pose(robot, skill_file, tmp_path):
    assert robot.say("reset") == "ok"
    data = tmp_path / "data"
    code, out, err = run_main(
        "deploy",
        "--skill",
        skill_file,
        "--robot",
        HOST,
        "--jack-pose",
        JACK,
        "--dry-run",
        "--data",
        str(data),
    )
    assert code == 0 and "dry run: at the approach pose" in out, (out, err)
    approach = json.loads(out.split("approach pose", 1)[1].split("]", 1)[0] + "]")
    tip = json.loads(robot.say("status"))["tip_m"]
    # over the jack at the approach pose (franky-sim's arm, left in its damping-only hold
    # once franky's motion ends, may sink under its own weight by some millimetres)
    assert np.linalg.norm(np.subtract(tip[:2], approach[:2])) < 2e-3, (tip, approach)
    assert approach[2] - 0.015 < tip[2] < approach[2] + 2e-3, (tip, approach)
    assert approach[2] > 0.15  # above the jack's mouth (z 100 mm): it never went down
    assert not data.exists()  # no run: nothing stored


def test_a_bad_skill_file_is_refused_before_anything_moves(robot, tmp_path):
    assert robot.say("reset") == "ok"
    before = json.loads(robot.say("status"))["tip_m"]
    bad = tmp_path / "bad.npz"
    np.savez(bad, header=np.array('{"format": "lfd-studio-skill", "version": 1}'))
    code, _, err = run_main("deploy", "--skill", str(bad), "--robot", HOST, "--jack-pose", JACK)
    assert code == 2 and "lacks the arrays" in err
    after = json.loads(robot.say("status"))["tip_m"]
    assert np.linalg.norm(np.subtract(after, before)) < 2e-4  # nothing moved


def _wait_descending(robot, timeout=60.0) -> None:
    """Until the tip, up at the approach pose (z 160 mm) first, is below 155 mm: the run's
    descent has begun."""
    t0 = time.monotonic()
    for done in (lambda z: z > 0.158, lambda z: z < 0.155):
        while not done(json.loads(robot.say("status"))["tip_m"][2]):
            assert time.monotonic() - t0 < timeout, "the run did not start"
            time.sleep(0.05)


def test_ctrl_c_stops_the_arm_and_stores_the_run_as_stopped(robot, skill_file, tmp_path):
    assert robot.say("reset") == "ok"
    data = tmp_path / "data"
    cmd = [sys.executable, "-m", "app.cli", "deploy", "--skill", skill_file, "--robot", HOST]
    proc = subprocess.Popen(
        [*cmd, "--jack-pose", JACK, "--data", str(data)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_descending(robot)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 2, err
    assert len(err.strip().splitlines()) == 1 and "stopped by Ctrl-C" in err, err
    assert "stored as stopped" in err
    a = np.array(json.loads(robot.say("status"))["tip_m"])
    time.sleep(0.5)
    b = np.array(json.loads(robot.say("status"))["tip_m"])
    assert np.linalg.norm(b - a) < 1e-3  # the arm stands
    with Store.open(data) as store:
        (info,) = store.runs.list()
        assert info["status"] == "stopped" and info["params"]["source"] == "robot"
        assert "interrupted" in [e["kind"] for e in store.runs.events(info["id"])]


def test_a_lost_connection_stops_and_says_so(robot, skill_file, tmp_path):
    """Last in the module: it kills the robot."""
    assert robot.say("reset") == "ok"

    def kill() -> None:
        _wait_descending(robot)
        robot.proc.kill()

    killer = threading.Thread(target=kill)
    killer.start()
    with Store.open(tmp_path / "data") as store:
        t0 = time.monotonic()
        with pytest.raises(DeployInterrupted, match="lost|left control") as exc:
            deploy(skill_file, HOST, JACK, store=store)
        killer.join()
        assert time.monotonic() - t0 < 60.0
        (info,) = store.runs.list()
        assert info["status"] == "stopped", exc.value
        kinds = [e["kind"] for e in store.runs.events(info["id"])]
        assert "lost" in kinds, kinds
    print(f"\nlost connection: {exc.value}")
