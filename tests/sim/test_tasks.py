"""Assembly tasks as data: the built-in tasks build and insert, a user's TOML file is a
task, a bad specification is one clear error, and the task follows the demonstrations."""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim import BUILTIN_TASKS, Cell, CellConfig, CellGeometry, InvalidParameter, load_task
from sim.cell.scripted import straight_insertion
from sim.cell.task import Task
from sim.execution.executor import Executor

SQUARE_PEG = """
name = "my_square_peg"
description = "a square peg of my own"
[part]
shape = "box"
width_mm = 9.0
height_mm = 9.0
length_mm = 24.0
chamfer_mm = 0.4
mass_g = 15.0
[hole]
clearance_mm = 0.08
depth_mm = 12.0
chamfer_mm = 0.8
[plan]
approach_height_mm = [6.0, 10.0]
"""

BASE = {
    "name": "t",
    "part": {"shape": "box", "width_mm": 10.0, "height_mm": 6.0, "length_mm": 25.0},
    "hole": {"clearance_mm": 0.1, "depth_mm": 12.0},
}


def _spec(**changes: dict) -> dict:
    spec = copy.deepcopy(BASE)
    for section, fields in changes.items():
        spec[section] = {**spec.get(section, {}), **fields}
    return spec


def test_the_built_in_tasks_and_their_play():
    assert set(BUILTIN_TASKS) == {"rj45", "usb_a", "peg_round_8", "peg_round_12", "peg_rect_12"}
    assert BUILTIN_TASKS["rj45"].geometry == CellGeometry()  # today's cell, unchanged
    plays = {n: round(t.clearance * 1e3, 4) for n, t in BUILTIN_TASKS.items()}
    assert plays == {
        "rj45": 0.2,
        "usb_a": 0.31,  # 12.5 x 5.12 mm around 12.0 x 4.5 mm: 0.25 and 0.31 per side
        "peg_round_8": 0.057,
        "peg_round_12": 0.1085,
        "peg_rect_12": 0.11,
    }
    summary = BUILTIN_TASKS["usb_a"].summary()
    assert summary["hole_mm"] == [12.5, 5.12] and summary["band_mm"] == 0.62
    assert summary["detent"] and not summary["latch"]


@pytest.mark.parametrize("name", ["usb_a", "peg_round_8", "peg_rect_12"])
def test_a_straight_insertion_seats_the_part(name):
    cell = Cell(CellConfig(task=load_task(name)))
    trace = straight_insertion(cell)
    assert trace.success and trace.latch_seen, (name, trace.final_depth)
    assert trace.final_depth == pytest.approx(cell.geometry.depth, abs=0.5e-3)
    assert trace.peak_force < 25.0


def test_a_round_hole_is_a_ring_of_walls_with_the_stated_clearance():
    cell = Cell(CellConfig(task=load_task("peg_round_8")))
    m = cell.model
    walls = [i for i in range(m.ngeom) if m.geom(i).name.startswith("jack_wall_")]
    g = cell.geometry
    assert len(walls) == g.hole_segments
    # each segment's inner face is at the hole's inscribed radius from the axis
    inner = np.hypot(m.geom_pos[walls, 0], m.geom_pos[walls, 1]) - m.geom_size[walls, 0]
    np.testing.assert_allclose(inner, g.plug_width / 2 + g.clearance, atol=1e-12)


def test_the_detent_pushes_back_near_full_depth():
    cell = Cell(CellConfig(task=load_task("usb_a")))
    trace = straight_insertion(cell, speed=0.004)
    g = cell.geometry
    assert g.detent_depth is not None
    fz = trace.force[:, 2]
    above = fz[(trace.depth > 1e-3) & (trace.depth < g.detent_depth - 1e-3)]
    at = fz[(trace.depth > g.detent_depth - 0.5e-3) & (trace.depth < g.depth - 1e-3)]
    assert at.max() > 0.5 and at.max() > 5 * max(above.max(), 0.01)


def test_the_cell_knows_when_a_spring_touches_the_part():
    """A detent's ridge pushes the part at no fixed gap: the evaluation's wall rule must
    know (sim.evaluation.drag); a peg's hole has no spring."""
    for name, expected in (("usb_a", True), ("peg_round_8", False)):
        cell = Cell(CellConfig(task=load_task(name)))
        cell.reset()
        touched = []
        mouth = cell.mouth_position()
        for depth in np.linspace(0.0, cell.geometry.depth - 0.5e-3, 40):
            cell.set_target(mouth - [0.0, 0.0, depth])
            cell.step(150)
            touched.append(cell.touches_spring())
        assert any(touched) is expected, name
        assert not touched[0]


def test_a_task_holds_the_part_with_its_own_compliance():
    """The paper's damping for RJ45; across the insertion, less in the inner loop and more
    in the admittance for the others (from the part's engagement on)."""
    assert load_task("rj45").compliance.damping_ratio == 1.0
    assert load_task("rj45").compliance.admittance_damping == 5.0
    peg = load_task("peg_round_12").compliance
    assert peg.damping_ratio < 1.0 and peg.admittance_damping > 5.0
    cell = Cell(CellConfig(task=load_task("peg_round_12")))
    base = cell.controller.gains
    held = cell.compliant_gains()
    assert base.damping is None and base.damping_ratio is None
    k, d = held.arrays()
    _, d0 = base.arrays()
    assert d[:2] == pytest.approx(peg.damping_ratio * d0[:2]) and d[2:] == pytest.approx(d0[2:])


def test_a_task_from_a_toml_file(tmp_path: Path):
    path = tmp_path / "peg.toml"
    path.write_text(SQUARE_PEG)
    task = load_task(str(path))
    assert task.name == "my_square_peg" and task.clearance == pytest.approx(0.08e-3)
    assert task.geometry.plug_chamfer == pytest.approx(0.4e-3)
    assert task.plan.approach_height == pytest.approx((0.006, 0.010))
    assert Task.from_dict(task.as_dict()) == task
    cell = Cell(CellConfig(task=task))
    assert cell.task is task and cell.geometry.depth == pytest.approx(0.012)


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        (_spec(hole={"clearance_mm": -0.1}), "hole.clearance_mm must be within [0, 2]"),
        (
            {**_spec(), "hole": {"width_mm": 9.5, "height_mm": 7.0, "depth_mm": 12.0}},
            "the part does not fit its hole",
        ),
        (_spec(part={"chamfer_mm": 3.5}), "part.chamfer_mm (3.5) must be less than half"),
        (_spec(part={"diameter_mm": 8.0}), "a box part takes part.width_mm"),
        (_spec(hole={"depth_mm": 24.0}), "hole.depth_mm (24) must be at least 2 mm shorter"),
        (_spec(hole={"colour": "red"}), "[hole] has unknown field(s) ['colour']"),
        ({**_spec(), "name": "Bad Name"}, "name must be 1-40 characters"),
        (_spec(part={"shape": "cone"}), "part.shape must be 'box' or 'cylinder'"),
        (_spec(compliance={"damping_ratio": 0.05}), "compliance.damping_ratio must be within"),
        (_spec(compliance={"stiffness": 1.0}), "[compliance] has unknown field(s)"),
    ],
)
def test_a_bad_specification_is_one_clear_error(spec, words):
    with pytest.raises(InvalidParameter) as err:
        Task.from_dict(spec)
    assert words in str(err.value)


def test_unknown_tasks_and_bad_files_are_refused(tmp_path: Path):
    with pytest.raises(InvalidParameter, match="unknown task 'rj11'; built-in tasks: rj45"):
        load_task("rj11")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(InvalidParameter, match="bad.toml is not valid TOML"):
        load_task(str(bad))
    with pytest.raises(InvalidParameter, match="cannot read task file"):
        load_task(str(tmp_path / "missing.toml"))


def test_the_task_follows_the_demonstrations(scripted_demos, learned_model, reference):
    assert {d.meta["task"] for d in scripted_demos} == {"rj45"}
    assert learned_model.assembly_task == "rj45" and reference.task == "rj45"
    usb = Cell(CellConfig(task=load_task("usb_a")))
    with pytest.raises(InvalidParameter, match="taught on task 'rj45' but the cell holds task"):
        Executor(usb, reference)
    with pytest.raises(InvalidParameter, match="'usb_a'"):
        Executor(Cell(), replace(reference, task="usb_a"))


def test_learning_refuses_demonstrations_of_different_tasks(scripted_demos):
    from learning import learn
    from learning.errors import InvalidDemonstration

    mixed = [scripted_demos[0], replace(scripted_demos[1], meta={"task": "usb_a"})]
    with pytest.raises(InvalidDemonstration, match="different assembly tasks"):
        learn(mixed)
