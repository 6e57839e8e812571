"""``--task NAME|FILE.toml`` from the command line, end to end (real cells, real files).

A square peg of this module's own (a TOML file no other test names) goes through
``demo synth --task FILE``, ``learn`` (task frames as REST learns them), ``execute``
and a small ``sweep`` in real ``lfd-studio`` processes; bad tasks and a model run on
another task's cell exit 2 with one line naming both; ``experiment tasks --json``
has exactly its shape; ``bench sim --task`` measures that task's cell.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from app.cli import _TASKS
from app.model_io import load_model, save_model
from sim import BUILTIN_TASKS
from tests.support import run_cli, run_main

#: A 9 mm square peg with 0.15 mm per side, 12 mm deep: not a built-in task.
SQUARE_PEG = """\
name = "peg_square_9"
description = "a 9 mm square peg of the CLI tests' own"
[part]
shape = "box"
width_mm = 9.0
height_mm = 9.0
length_mm = 22.0
chamfer_mm = 0.4
mass_g = 18.0
[hole]
clearance_mm = 0.15
depth_mm = 12.0
chamfer_mm = 1.0
"""
POSES = "0,0,0;12,-8,6;-10,10,-8"


def _one_error_line(proc: subprocess.CompletedProcess[str], pattern: str) -> None:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lfd-studio: error:"), proc.stderr
    assert re.search(pattern, lines[0]), lines[0]


@pytest.fixture(scope="module")
def square(tmp_path_factory) -> dict[str, Path]:
    """The square peg's file, 3 demonstrations at 3 jack poses and the model from them."""
    root = tmp_path_factory.mktemp("square")
    spec = root / "peg_square_9.toml"
    spec.write_text(SQUARE_PEG)
    demos = root / "demos"
    argv = ["demo", "synth", "--task", str(spec), "--count", "3", "--seed", "7"]
    proc = run_cli(*argv, "--fixture-poses", POSES, "--out", str(demos), "--json")
    assert proc.returncode == 0, proc.stderr
    synth = json.loads(proc.stdout)
    assert synth["task"] == "peg_square_9" and synth["all_success"]
    model = root / "model.npz"
    argv = ["learn", "--demos", str(demos), "--clusters", "6", "--components", "8"]
    proc = run_cli(*argv, "--out", str(model), "--json")
    assert proc.returncode == 0, proc.stderr
    learned = json.loads(proc.stdout)
    # REST's "auto": demonstrations at more than one jack pose learn a TP model.
    assert learned["task"] == "peg_square_9"
    assert learned["task_parameterised"] and learned["frames"] == ["jack"]
    return {"spec": spec, "demos": demos, "model": model, "root": root}


def test_the_cli_names_every_built_in_task():
    assert _TASKS.split(", ") == list(BUILTIN_TASKS)


def test_a_user_task_demonstrations_name_it(square):
    index = json.loads((square["demos"] / "index.json").read_text())
    assert index["task"] == "peg_square_9"
    assert {d["meta"]["task"] for d in index["demonstrations"]} == {"peg_square_9"}
    assert load_model(square["model"]).assembly_task == "peg_square_9"


def test_a_user_task_model_executes_at_a_moved_jack(square):
    spec, model = str(square["spec"]), str(square["model"])
    proc = run_cli("execute", "--model", model, "--task", spec, "--fixture-pose", "6,4,3", "--json")
    assert proc.returncode == 0, proc.stderr
    run = json.loads(proc.stdout)
    assert run["outcome"] == "success" and run["task"] == "peg_square_9"
    assert run["dry_run"]["safe"]
    assert run["fixture_pose"] == pytest.approx({"x_mm": 6, "y_mm": 4, "yaw_deg": 3}, abs=1e-6)


def test_a_user_task_sweep_checks_every_jack_pose(square):
    argv = ["sweep", "--model", str(square["model"]), "--task", str(square["spec"])]
    argv += ["--grid", "jack_x_mm=-6,6", "--fixed", "jack_yaw_deg=4", "--backend", "serial"]
    proc = run_cli(*argv, "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert res["task"] == "peg_square_9" and res["backend"] == "threads"
    assert res["dry_run_poses"] == 2 and res["cases"] == 2
    assert [r["outcome"] for r in res["rows"]] == ["success", "success"], res["rows"]


def test_learn_task_frames_off_gives_a_plain_model(square, tmp_path):
    argv = ["learn", "--demos", str(square["demos"]), "--clusters", "6", "--components", "8"]
    code, _, err = run_main(*argv, "--task-frames", "off", "--out", str(tmp_path / "plain.npz"))
    assert code == 0, err
    plain = load_model(tmp_path / "plain.npz")
    assert plain.frame_names == () and plain.assembly_task == "peg_square_9"


def test_a_model_on_another_task_s_cell_exits_2_naming_both(square):
    model = str(square["model"])
    _one_error_line(
        run_cli("execute", "--model", model, "--task", "usb_a"),
        r"taught on task 'peg_square_9' but the cell holds task 'usb_a'",
    )
    _one_error_line(
        run_cli("sweep", "--model", model, "--task", "rj45", "--grid", "shift_mm=1,2"),
        r"taught on task 'peg_square_9' but the cell holds task 'rj45'",
    )
    # Without --task, the model's own task, which is no built-in: its file is needed.
    _one_error_line(
        run_cli("execute", "--model", model), r"'peg_square_9', which is not built in.*--task"
    )


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["demo", "synth", "--task", "rj46", "--out", "OUT"], r"--task: unknown task 'rj46'"),
        (["bench", "sim", "--task", "BROKEN"], r"--task: .*broken.toml is not valid TOML"),
        (["execute", "--model", "MODEL", "--task", "NEGATIVE"], r"--task: .*clearance"),
        (["experiment", "tasks", "--task", "nope"], r"unknown task 'nope'; built-in tasks"),
        (["experiment", "vibration", "--task", "MISSING", "--out", "OUT"], r"cannot read task"),
        (["experiment", "generalise", "--task", "x", "--out", "OUT"], r"unknown task 'x'"),
    ],
)
def test_a_bad_task_exits_2_with_one_line(square, tmp_path, argv, says):
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "oops\n')
    negative = tmp_path / "negative.toml"
    negative.write_text(SQUARE_PEG.replace("clearance_mm = 0.15", "clearance_mm = -0.1"))
    subs: dict[str, str] = {
        "OUT": str(tmp_path / "out"),
        "MODEL": str(square["model"]),
        "BROKEN": str(broken),
        "NEGATIVE": str(negative),
        "MISSING": str(tmp_path / "missing.toml"),
    }
    _one_error_line(run_cli(*[subs.get(str(a), str(a)) for a in argv]), says)


def test_a_sweep_s_dry_run_checks_the_design_s_jack_poses(learned_model, tmp_path):
    """A plain RJ45 model stays where it was taught: at the default pose it is safe; with
    the jack 5 mm away (the part lands on the hole's top) the dry run refuses it, and the
    sweep names that pose."""
    model = str(save_model(learned_model, tmp_path / "rj45.npz"))
    code, _, err = run_main(
        "sweep", "--model", model, "--grid", "jack_x_mm=0,5", "--backend", "serial"
    )
    assert code == 2
    assert re.search(r"refused the reference with the jack at x_mm 5, y_mm 0, yaw_deg 0", err)


def test_bench_sim_measures_the_task_s_cell():
    code, out, err = run_main("bench", "sim", "--task", "peg_round_12", "--json")
    assert code == 0, err
    figures = json.loads(out)
    assert figures["task"] == "peg_round_12"
    assert figures["rtf_contact"] > 1.0 and figures["contacts"] > 0


def test_experiment_tasks_json_has_its_shape_and_outcomes(tmp_path):
    proc = run_cli(
        "experiment", "tasks", "--task", "peg_rect_12", "--trials", "1", "--json",
        "--out", str(tmp_path),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # quiet under --json
    out = json.loads(proc.stdout)
    assert list(out) == ["rows"] and len(out["rows"]) == 1
    row = out["rows"][0]
    assert list(row) == [
        "task", "clearance_mm", "band_mm", "cases", "peak_force_n", "spread", "p95_ratio",
    ]  # fmt: skip
    assert row["task"] == "peg_rect_12"
    clearance = BUILTIN_TASKS["peg_rect_12"].clearance * 1e3
    assert row["clearance_mm"] == pytest.approx(clearance, abs=1e-4)
    assert row["band_mm"] == pytest.approx(2 * clearance, abs=1e-4)
    assert row["cases"] == {
        "nominal": "success",
        "vib_0.5hz": "success",
        "vib_1hz": "success",
        "vib_1.5hz": "success",
        "shift_2mm": "success",
        "over_band": "stopped",
    }
    assert 0 < row["peak_force_n"] <= 25.0
    assert row["spread"] >= 0 and row["p95_ratio"] > 0
    assert (tmp_path / "figure_tasks.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((tmp_path / "tasks.json").read_text())["rows"][0]["task"] == "peg_rect_12"
