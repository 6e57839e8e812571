"""``lfd-studio execute`` and ``lfd-studio experiment`` end to end (real cell, real files)."""

from __future__ import annotations

import csv
import json
import re

import pytest

from app.model_io import save_model
from tests.support import run_main


@pytest.fixture(scope="module")
def model_file(learned_model, tmp_path_factory):
    return str(save_model(learned_model, tmp_path_factory.mktemp("model") / "model.npz"))


def test_execute_json_reports_success_under_vibration(model_file):
    code, out, _ = run_main(
        "execute", "--model", model_file, "--vibration-hz", "1", "--amplitude-mm", "1", "--json"
    )
    assert code == 0
    res = json.loads(out)
    assert res["outcome"] == "success" and res["dry_run"]["safe"]
    assert res["summary"]["classification"] == "vibration"
    assert res["summary"]["controller"] == "admittance"


def test_execute_takes_the_safety_stop_s_limits(model_file):
    """The same 1 mm vibration that succeeds above stops under a 0.5 mm limit; the stop
    names the limit it was given."""
    argv = ["execute", "--model", model_file, "--vibration-hz", "1", "--amplitude-mm", "1"]
    code, out, _ = run_main(*argv, "--amplitude-limit-mm", "0.5", "--json")
    assert code == 1
    res = json.loads(out)
    assert res["outcome"] == "stopped", res["summary"]["events"]
    stop = next(e for e in res["summary"]["events"] if e["kind"] == "stop")
    assert re.search(r"above the limit 0.5 mm", stop["reason"]), stop


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["execute", "--model", "/nonexistent/model.npz"], "no model file"),
        (["execute", "--model", "MODEL", "--vibration-hz", "1"], "needs both"),
        (["execute", "--model", "MODEL", "--shift-mm", "50"], "shift must be within"),
        (
            ["execute", "--model", "MODEL", "--vibration-hz", "9", "--amplitude-mm", "1"],
            r"frequency must be in \(0, 5\] Hz",
        ),
        (
            ["execute", "--model", "MODEL", "--amplitude-band-mm", "3"],
            r"amplitude band must be within \[0, 2\] mm, got 3",
        ),
        (["execute", "--model", "MODEL", "--force-limit-n", "0.5"], r"force limit .*\[1, 200\] N"),
        (["experiment", "vibration", "--amplitude-mm", "-1", "--out", "OUT"], "amplitude-mm"),
        (["experiment", "vibration", "--trials", "0", "--out", "OUT"], r"--trials must be"),
        (["experiment", "vibration", "--frequencies", "1,x", "--out", "OUT"], "comma-separated"),
    ],
)
def test_bad_cli_input_gives_one_line_and_exit_2(model_file, tmp_path, argv, match):
    argv = [model_file if a == "MODEL" else str(tmp_path) if a == "OUT" else a for a in argv]
    code, out, err = run_main(*argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lfd-studio: error:")
    assert re.search(match, lines[0])


def test_experiment_vibration_writes_table_and_figures(model_file, tmp_path):
    code, out, _ = run_main(
        "experiment",
        "vibration",
        "--frequencies",
        "1.0",
        "--trials",
        "2",
        "--model",
        model_file,
        "--out",
        str(tmp_path),
        "--json",
    )
    assert code == 0
    res = json.loads(out)
    rows = res["rows"]
    assert {r["controller"] for r in rows} == {"admittance", "impedance"}
    for r in rows:
        assert set(r) >= {
            "freq_hz",
            "controller",
            "avg_fx",
            "avg_fy",
            "avg_fz",
            "peak_f",
            "success",
            "stopped",
            "avg_abs_fy",
            "avg_abs_fy_std",
            "p95_abs_fy",
        }
        assert r["trials"] == 2 and r["p95_abs_fy"] >= r["avg_abs_fy"] > 0
    assert len(res["phases_rad"]) == 2 and set(res["spread"]) == {"admittance", "impedance"}
    with (tmp_path / "table1.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 2
    for name in ("figure6_forces.png", "figure7_trajectory.png", "figure_frequency_response.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_experiment_disturbance_sweep_accuracy(model_file):
    code, out, _ = run_main("experiment", "disturbance", "--model", model_file, "--json")
    assert code == 0
    res = json.loads(out)
    assert len(res["cases"]) == 16
    assert res["accuracy"] >= 0.95
    assert {c["expected"] for c in res["cases"]} == {"none", "translation", "vibration"}
