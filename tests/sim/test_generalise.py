"""Generalisation to new jack poses (issue 12): a task-parameterised model taught at three
jack poses inserts at new ones, inside the taught range and up to 1.5 times beyond it; a plain
model from the same demonstrations does not; the orientation follows the jack; the vibration
experiment still behaves at a moved, yawed jack; a model in other frames is refused.

The demonstrations, both models and the 40 executions run once per module (real cells).
"""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import pytest

from learning import Frame as TaskFrame
from learning import LearnedModel, learn
from sim import Cell, Demonstration, Disturbance, FixturePose, InvalidParameter
from sim.control.reference import Reference
from sim.execution.executor import ExecutionConfig, Executor
from sim.experiments.generalise import (
    demo_situations,
    is_inside,
    new_poses,
    reference_for_cell,
    taught_box,
    taught_poses,
    varying_frames,
)
from sim.experiments.generalise_experiment import (
    GeneraliseConfig,
    generalise_experiment,
    teach_and_learn,
)

CONFIG = GeneraliseConfig()  # 6 demonstrations at 3 poses over +-30 mm, +-15 deg; 10 + 10 new
#: A pose inside the taught range that was not taught, moved and yawed.
MOVED = FixturePose.from_mm_deg(22.0, -17.0, 12.0)


@pytest.fixture(scope="module")
def taught() -> tuple[list[Demonstration], dict[str, LearnedModel]]:
    demos, models = teach_and_learn(CONFIG)
    assert models is not None
    return demos, models


@pytest.fixture(scope="module")
def experiment(taught) -> dict:
    demos, models = taught
    return generalise_experiment(CONFIG, models=models, demos=demos)


def _angle_deg(qa: np.ndarray, qb: np.ndarray) -> float:
    return math.degrees(2.0 * math.acos(min(1.0, abs(float(np.dot(qa, qb))))))


def test_the_taught_poses_span_the_range_and_the_new_ones_lie_where_asked(taught, experiment):
    demos, _ = taught
    assert all(d.success for d in demos)
    poses = CONFIG.taught_list()
    assert [d.fixture_pose for d in demos] == [poses[i % 3] for i in range(6)]
    lo, hi = taught_box(poses)
    np.testing.assert_allclose(lo, [-0.03, -0.03, -math.radians(15)], atol=1e-12)
    np.testing.assert_allclose(hi, [0.03, 0.03, math.radians(15)], atol=1e-12)
    rows = experiment["rows"]
    assert len(rows) == 40 and not experiment["cancelled"]
    for name in ("tp", "plain"):
        mine = [r for r in rows if r["model"] == name]
        assert [r["inside"] for r in mine] == [True] * 10 + [False] * 10
    for r in rows:
        x, y, yaw = r["pose"]
        scale = max(abs(x) / 30.0, abs(y) / 30.0, abs(yaw) / 15.0)
        assert (scale <= 1.0 + 1e-4) == r["inside"] and scale <= 1.5 + 1e-4
    json.dumps(experiment)  # the REST side stores it as is


def test_tp_model_inserts_at_new_poses_and_the_plain_model_does_not(experiment):
    rates = experiment["rates"]
    assert rates["tp"]["inside"]["runs"] == 10 and rates["tp"]["outside"]["runs"] == 10
    assert rates["tp"]["inside"]["success"] >= 9, experiment["rows"]
    assert rates["tp"]["outside"]["success"] >= 8, experiment["rows"]
    assert rates["plain"]["outside"]["success"] <= 4, "the plain model fails most outside poses"
    for r in experiment["rows"]:
        if r["success"]:  # full depth with the latch: the cell's own success
            assert r["latch"] and r["final_depth_mm"] >= 14.0 and not r["stopped"]
        assert r["peak_force_n"] <= ExecutionConfig().evaluation.force_limit + 5.0


def test_the_orientation_follows_the_jack(taught):
    _, models = taught
    cell = Cell()
    cell.set_fixture_pose(MOVED)
    ref = reference_for_cell(models["tp"], cell)
    assert ref.orientation is not None
    assert _angle_deg(ref.orientation[-1], cell.aligned_orientation()) < 0.5
    frame = cell.jack_frame()
    end = (ref.position[-1] - frame.origin) @ frame.rotation  # in the jack's frame
    assert np.abs(end[:2]).max() < 5e-4 and end[2] < -(cell.geometry.depth - 0.001)
    res = Executor(cell, ref).run()
    assert res.outcome == "success"
    assert _angle_deg(cell.target_orientation, cell.aligned_orientation()) < 0.2
    assert _angle_deg(cell.state().tcp_quat, cell.aligned_orientation()) < 1.0
    # The plain model keeps its taught heading (about the default yaw) wherever the jack is.
    plain = reference_for_cell(models["plain"], cell)
    assert plain.orientation is not None
    assert _angle_deg(plain.orientation[-1], cell.aligned_orientation()) > 5.0


def test_vibration_at_a_moved_yawed_jack_1mm_succeeds_and_2mm_stops_safely(taught):
    _, models = taught
    cell = Cell()
    cell.set_fixture_pose(MOVED)
    ref = reference_for_cell(models["tp"], cell)
    cfg = ExecutionConfig()
    ok = Executor(cell, ref, cfg).run(Disturbance(kind="vibration", amplitude=0.001, frequency=1.0))
    s = ok.summary
    assert ok.outcome == "success", s["events"]
    assert ok.record.latch[-1] == 1.0 and ok.record.depth[-1] >= 0.014
    assert s["classification"] == "vibration"
    swing = ok.record.fixture[ok.record.t >= s["onset_s"]]  # the slide, along the jack's axis
    assert 0.0018 <= swing.max() - swing.min() <= 0.0021
    bad = Executor(cell, ref, cfg).run(
        Disturbance(kind="vibration", amplitude=0.002, frequency=1.0)
    )
    s = bad.summary
    assert bad.outcome == "stopped"
    assert float(s["stop_s"]) - float(s["onset_s"]) <= 2.0  # type: ignore[arg-type]
    stops = [e for e in bad.record.events if e["kind"] == "stop"]
    assert len(stops) == 1 and "vibration amplitude" in stops[0]["reason"]
    assert np.linalg.norm(bad.record.force, axis=1).max() <= cfg.evaluation.force_limit
    kinds = [e["kind"] for e in bad.record.events]
    assert kinds.index("stop") < kinds.index("hold") < kinds.index("backed_off")


def test_a_vibration_along_a_yawed_slide_is_judged_along_the_slide(taught):
    """At yaw 30 deg a 1.4 mm vibration of the slide is 1.21 mm along base y: judged per
    base axis it would sit in the band. The evaluation turns with the jack: 1.4 mm
    stops within one period, 1.0 mm does not."""
    _, models = taught
    cell = Cell()
    cell.set_fixture_pose(FixturePose.from_mm_deg(0.0, 0.0, 30.0))
    ref = reference_for_cell(models["tp"], cell)
    ex = Executor(cell, ref, ExecutionConfig())
    bad = ex.run(Disturbance(kind="vibration", amplitude=0.0014, frequency=1.0))
    s = bad.summary
    assert bad.outcome == "stopped", s["events"]
    assert float(s["stop_s"]) - float(s["engaged_s"]) <= 1.0  # type: ignore[arg-type]
    assert not s["stop_too_late"]
    stop = next(e for e in bad.record.events if e["kind"] == "stop")
    assert "along y of the jack" in stop["reason"]
    ok = ex.run(Disturbance(kind="vibration", amplitude=0.001, frequency=1.0))
    assert ok.outcome == "success", ok.summary["events"]
    assert ok.record.amplitude[:, 1].max() == pytest.approx(0.001, abs=0.1e-3)


def test_a_model_in_other_frames_is_refused_with_the_frames(taught):
    demos, models = taught
    cell = Cell()
    other = [{"table": s["jack"], "start": s["start"]} for s in demo_situations(demos[:2])]
    odd = learn(demos[:2], frames=other, align_frame="table")
    with pytest.raises(InvalidParameter, match=r"\['table'.*'start', 'jack'") as err:
        reference_for_cell(odd, cell)
    assert isinstance(err.value, ValueError)
    # A plain model runs as taught.
    plain = reference_for_cell(models["plain"], cell)
    np.testing.assert_array_equal(plain.position, Reference.from_model(models["plain"]).position)


def test_frames_the_same_in_every_demonstration_are_left_out():
    jack = [TaskFrame.planar(0.5 + 0.03 * i, 0.0, 0.1 * i) for i in range(3)]
    home = TaskFrame.planar(0.5, 0.0, 0.0, z=0.16)
    same = [{"start": home, "jack": j} for j in jack]
    assert varying_frames(same) == ["jack"]
    moved = [
        {"start": TaskFrame.planar(0.5, 0.01 * i, 0.0, z=0.16), "jack": j}
        for i, j in enumerate(jack)
    ]
    assert varying_frames(moved) == ["start", "jack"]


@pytest.mark.parametrize("seed", range(8))
def test_spread_poses_are_not_on_a_line_and_draws_are_seeded(seed):
    poses = taught_poses(3, seed, xy=0.03, yaw=math.radians(15))
    xy = np.array([[p.x, p.y] for p in poses])
    assert abs(np.linalg.det(np.cov(xy.T))) > 1e-8  # a triangle, not a line
    box = taught_box(poses)
    drawn = new_poses(5, 5, seed, xy=0.03, yaw=math.radians(15), factor=1.5)
    assert drawn == new_poses(5, 5, seed, xy=0.03, yaw=math.radians(15), factor=1.5)
    assert [is_inside(p, box) for p in drawn] == [True] * 5 + [False] * 5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"demos": 1}, r"demos must be .* \[2, 100\]"),
        ({"taught_poses": 0}, r"taught_poses must be .* \[1, 6\]"),
        ({"taught_poses": 7}, r"taught_poses must be .* \[1, 6\]"),
        ({"taught_xy": 0.05}, "allowed range"),
        ({"taught_yaw": math.radians(25)}, "allowed range"),
        ({"inside": 0, "outside": 0}, "at least one new pose"),
        ({"poses": ({"x": 0.07},)}, "60 mm"),
        ({"outside_factor": 0.5}, r"outside_factor must be within \[1, 3\]"),
    ],
)
def test_bad_experiment_parameters_are_refused(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        GeneraliseConfig(**kwargs)


def test_a_stop_ends_the_experiment_after_the_run_in_progress(taught):
    _, models = taught
    cfg = GeneraliseConfig(poses=(MOVED, FixturePose()))
    stop = threading.Event()
    seen: list[float] = []

    def progress(fraction: float) -> None:
        seen.append(fraction)
        stop.set()

    out = generalise_experiment(cfg, models=models, progress=progress, stop_event=stop)
    assert out["cancelled"] and len(out["rows"]) == 1 and seen == [0.25]
