"""Sweeps over the jack's pose: a task-parameterised model moves with the jack, a plain one
stays where it was taught; each row is what one headless execution at that pose gives.

Real cells and real worker processes: four scripted demonstrations along the jack's Y
range learn the task-parameterised model; the plain one is the session's sample model
(six demonstrations at the default pose). A three-case sweep along ``jack_y_mm`` per
model on the serial backend, the TP one again on the process backend.
"""

from __future__ import annotations

import pytest

from app.runtime import worker_tasks
from app.runtime.sweep_backends import run_cases
from app.runtime.sweep_run import SweepRun
from app.runtime.worker_main import TaskContext
from learning import LearnedModel, learn
from sim import Disturbance, FixturePose
from sim.execution.executor import ExecutionConfig
from sim.experiments.generalise import demo_situations
from sim.experiments.sweep import SweepDesign
from sim.teaching.demonstrator import synthesize_many

#: Taught along Y, within +-30 mm of the default pose; swept at both ends and the middle.
TAUGHT_Y_MM = (-30.0, -10.0, 10.0, 30.0)
SWEPT_Y_MM = [-25.0, 0.0, 25.0]


@pytest.fixture(scope="module")
def models(learned_model) -> dict[str, LearnedModel]:
    poses = [FixturePose.from_mm_deg(0.0, y, 0.0) for y in TAUGHT_Y_MM]
    demos = synthesize_many(len(poses), seed=5, fixture_poses=poses)
    assert all(d.success for d in demos)
    situations = demo_situations(demos)
    tp = learn(demos, frames=[{"jack": s["jack"]} for s in situations])
    assert tp.frame_names and not learned_model.frame_names
    return {"tp": tp, "plain": learned_model}


def _headless(model: LearnedModel, y_mm: float) -> dict:
    """One headless execution at jack offset ``y_mm``, as a run from the server does it."""
    payload = {
        "learned": model,
        "pose": FixturePose.from_mm_deg(0.0, y_mm, 0.0),
        "config": ExecutionConfig(),
        "disturbance": Disturbance(),
    }
    return worker_tasks.headless_run(payload, TaskContext(None, None)).summary


def test_a_pose_sweep_moves_a_tp_model_with_the_jack_and_matches_single_executions(models):
    design = SweepDesign.from_dict({"grid": {"jack_y_mm": SWEPT_Y_MM}})
    assert [c.fixture_pose().y_mm for c in design.cases()] == pytest.approx(SWEPT_Y_MM)
    rows = {
        name: run_cases("serial", SweepRun(model=worker_tasks.sweep_model(m), cases=design.cases()))
        for name, m in models.items()
    }
    for name, got in rows.items():
        assert [r["params"] for r in got] == [{"jack_y_mm": y} for y in SWEPT_Y_MM], name
    outcomes = {name: [r["outcome"] for r in got] for name, got in rows.items()}
    assert outcomes["tp"] == ["success"] * 3, rows["tp"]
    # The plain model inserts where it was taught (the middle) and misses the jack 25 mm
    # away, where the TP model follows it.
    assert outcomes["plain"][1] == "success" and "success" not in outcomes["plain"][::2], outcomes
    for name, i in (("tp", 2), ("plain", 0)):
        s = _headless(models[name], SWEPT_Y_MM[i])
        row = rows[name][i]
        assert row["outcome"] == s["outcome"] and row["classification"] == s["classification"]
        assert row["peak_force_n"] == s["peak_force_n"] and row["duration_s"] == s["duration_s"]
        assert row["mean_abs_force_n"] == s["avg_abs_force_n"]
        assert row["final_depth_mm"] == pytest.approx(float(s["final_depth_m"]) * 1e3)
    # Worker processes place the jack per case too (cases in another order, two workers
    # whose cells keep the pose of their last case): the same rows.
    shuffled = design.cases([2, 0, 1])
    tp = worker_tasks.sweep_model(models["tp"])
    assert run_cases("process", SweepRun(model=tp, cases=shuffled, workers=2)) == rows["tp"]
