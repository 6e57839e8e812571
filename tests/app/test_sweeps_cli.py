"""``lfd-studio sweep``: the same numbers as single ``execute`` calls; bad designs exit 2."""

from __future__ import annotations

import json

import pytest

from app.model_io import save_model
from tests.support import run_main


@pytest.fixture(scope="module")
def model_file(learned_model, tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep-cli") / "sample.npz"
    save_model(learned_model, path)
    return str(path)


def test_a_sweep_matches_single_execute_calls_case_for_case(model_file, tmp_path):
    out = tmp_path / "out"
    code, text, _ = run_main(
        *["sweep", "--model", model_file, "--grid", "amplitude_mm=0.5:2.0:2"],
        *["--grid", "frequency_hz=0.5,2", "--workers", "2", "--out", str(out), "--json"],
    )
    assert code == 0
    result = json.loads(text)
    rows = result["rows"]
    assert [r["params"] for r in rows] == [
        {"amplitude_mm": a, "frequency_hz": f} for a in (0.5, 2.0) for f in (0.5, 2.0)
    ]
    assert sum(result["outcomes"].values()) == 4 and result["outcomes"]["error"] == 0
    for row in rows:
        p = row["params"]
        code, text, _ = run_main(
            *["execute", "--model", model_file, "--json"],
            *["--vibration-hz", str(p["frequency_hz"]), "--amplitude-mm", str(p["amplitude_mm"])],
        )
        s = json.loads(text)["summary"]
        assert code == (0 if s["outcome"] == "success" else 1)
        assert row["outcome"] == s["outcome"]
        assert row["classification"] == s["classification"]
        assert row["stop_s"] == s["stop_s"]
        assert row["peak_force_n"] == s["peak_force_n"]
        assert row["mean_abs_force_n"] == s["avg_abs_force_n"]
        assert row["amplitude_estimate_mm"] == pytest.approx(s["amplitude_estimate_m"] * 1e3)
        assert row["duration_s"] == s["duration_s"]
    # 2 mm is twice the 1 mm limit: those cases stop; 0.5 mm inserts.
    assert {r["outcome"] for r in rows if r["params"]["amplitude_mm"] == 2.0} == {"stopped"}
    assert {r["outcome"] for r in rows if r["params"]["amplitude_mm"] == 0.5} == {"success"}
    csv_lines = (out / "rows.csv").read_text().splitlines()
    assert csv_lines[0].startswith("index,amplitude_mm,frequency_hz,outcome")
    assert len(csv_lines) == 5
    for png in ("sweep_outcome.png", "sweep_fy.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--grid", "jack=1,2"], "unknown axis 'jack'; allowed axes: amplitude_mm"),
        (["--grid", "amplitude_mm=0.5:9:3"], "amplitude_mm must be in (0, 5] mm"),
        (["--random", "frequency_hz=0.1:2", "--samples", "100001"], "samples in [1, 100000]"),
        ([], "exactly one of"),
    ],
)
def test_bad_designs_exit_2_naming_what_is_allowed(model_file, args, says):
    code, _, err = run_main("sweep", "--model", model_file, *args)
    assert code == 2
    assert says in err
