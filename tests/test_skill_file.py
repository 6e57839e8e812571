"""Skill files: executing a skill loaded back from its file in the studio's cell is the same
run as executing the model it was exported from; bad files are refused with a reason."""

from __future__ import annotations

import numpy as np
import pytest

from app.skill_io import InvalidSkill, export_skill, skill_config, skill_from_bytes, skill_to_bytes
from sim import Cell, CellConfig
from sim.cell.fixture import FixturePose
from sim.execution.executor import ExecutionConfig, Executor
from sim.experiments.generalise import reference_for_cell


def test_a_skill_runs_as_its_model(learned_model):
    cell = Cell(CellConfig())
    cell.set_fixture_pose(FixturePose.from_mm_deg(10.0, -5.0, 8.0))
    skill = skill_from_bytes(skill_to_bytes(export_skill(learned_model, cell)))
    config = ExecutionConfig(evaluation=skill_config(skill), admittance=skill.admittance)
    a = Executor(cell, reference_for_cell(learned_model, cell), config).run()
    b = Executor(cell, skill.reference(), config).run()
    assert a.outcome == b.outcome
    for name, trace in a.record.traces.items():
        assert np.array_equal(trace, b.record.traces[name]), name
    k = skill.stiffness[:, :3]
    assert 10.0 <= k.min() and k.max() <= 3000.0 and k.min() < k.max()


@pytest.mark.parametrize(
    ("data", "match"),
    [(b"not a zip", "not a readable skill"), (b"", "not a readable skill")],
)
def test_bad_bytes_are_refused(data, match):
    with pytest.raises(InvalidSkill, match=match):
        skill_from_bytes(data)
