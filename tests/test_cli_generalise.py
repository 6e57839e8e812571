"""``lfd-studio experiment generalise`` and ``execute --fixture-pose`` end to end (real cells,
real files), on a small experiment: 2 demonstrations at 2 jack poses, 1 + 1 new poses."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.support import run_main


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("generalise")
    argv = ["experiment", "generalise", "--demos", "2", "--taught-poses", "2"]
    argv += ["--inside", "1", "--outside", "1", "--seed", "4", "--out", str(out), "--json"]
    code, text, _ = run_main(*argv)
    assert code == 0
    return json.loads(text), out


def test_generalise_json_has_one_row_per_execution_and_rates(small):
    res, out = small
    rows = res["rows"]
    assert len(rows) == 4 and [r["model"] for r in rows] == ["tp", "plain", "tp", "plain"]
    assert [r["inside"] for r in rows] == [True, True, False, False]
    for r in rows:
        assert set(r) >= {"pose", "inside", "model", "success", "stopped", "peak_force_n"}
        assert len(r["pose"]) == 3 and r["outcome"] in ("success", "failed", "stopped")
        assert r["success"] == (r["outcome"] == "success")
    for name in ("tp", "plain"):
        mine = [r for r in rows if r["model"] == name]
        for where, inside in (("inside", True), ("outside", False)):
            rate = res["rates"][name][where]
            sel = [r for r in mine if r["inside"] == inside]
            assert rate["runs"] == len(sel) and rate["success"] == sum(r["success"] for r in sel)
    assert len(res["taught_poses"]) == 2 and len(res["demos"]) == 2
    png = out / "generalise_poses.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and res["figure"] == str(png)
    assert json.loads((out / "generalise.json").read_text())["rows"] == rows


def test_execute_at_a_moved_jack_moves_the_tp_model(small):
    res, _ = small
    x, y, yaw = res["rows"][0]["pose"]  # the inside pose, where the TP model inserted
    assert res["rows"][0]["success"] and not res["rows"][1]["success"]
    pose = f"{x:.3f},{y:.3f},{yaw:.3f}"
    code, text, _ = run_main(
        "execute", "--model", res["models"]["tp"], "--fixture-pose", pose, "--json"
    )
    run = json.loads(text)
    assert code == 0 and run["outcome"] == "success" and run["dry_run"]["safe"]
    assert run["fixture_pose"] == pytest.approx({"x_mm": x, "y_mm": y, "yaw_deg": yaw}, abs=1e-3)
    # The plain model runs as taught: at the moved jack the dry run sees it hit the jack.
    code, text, err = run_main("execute", "--model", res["models"]["plain"], "--fixture-pose", pose)
    assert code == 2 and text == "" and "dry run refused" in err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["experiment", "generalise", "--demos", "1", "--out", "OUT"], r"demos must be"),
        (["experiment", "generalise", "--taught-poses", "0", "--out", "OUT"], "taught_poses"),
        (["experiment", "generalise", "--poses", "70,0,0", "--out", "OUT"], "--poses entry 1"),
        (["experiment", "generalise", "--taught", "0,0", "--out", "OUT"], "three numbers"),
        (["experiment", "generalise", "--range-mm", "50", "--out", "OUT"], "allowed range"),
        (["experiment", "generalise", "--workers", "0", "--out", "OUT"], "--workers"),
        (["execute", "--model", "M.npz", "--fixture-pose", "0,0,40"], "30 deg"),
        (["execute", "--model", "M.npz", "--fixture-pose", "1,2"], "--fixture-pose entry 1"),
    ],
)
def test_bad_generalise_input_gives_one_line_and_exit_2(tmp_path, argv, match):
    argv = [str(tmp_path) if a == "OUT" else a for a in argv]
    code, out, err = run_main(*argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lfd-studio: error:")
    assert re.search(match, lines[0])
