"""``scripts/stop_table.py``: the stop table over several taught references, on a
process pool, with its summary against the resolution band (real runs)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from tests.support import run_python

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "stop_table.py"


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return run_python(str(SCRIPT), *args, timeout=300)


def test_two_taught_references_on_two_processes_are_summarised_against_the_band():
    res = _run(
        "--amplitudes", "1.0,1.5", "--frequencies", "3", "--trials", "0",
        "--demo-seeds", "0-1", "--processes", "2",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    table = json.loads(res.stdout)
    rows = table["rows"]
    assert sorted({r["demo_seed"] for r in rows}) == [0, 1]
    assert len(rows) == 4 and len(res.stderr.strip().splitlines()) == 4  # progress per case
    big = [r for r in rows if r["amplitude_mm"] == 1.5]
    assert all(r["outcome"] == "stopped" and r["in_time"] for r in big)
    band = table["band"]
    assert band["limit_mm"] == 1.0 and band["band_top_mm"] == 1.4  # the play across
    assert band["late_at_or_above_top"] == "0/2" and band["late_cases"] == []
    small = [r for r in rows if r["amplitude_mm"] == 1.0]
    stopped = sum(r["stop_periods"] is not None for r in small)
    assert band["stopped_at_or_below_limit"] == f"{stopped}/2"


def test_bad_seed_list_is_one_readable_error():
    res = _run("--demo-seeds", "0-x")
    assert res.returncode == 2
    assert "not a number list" in res.stderr.strip().splitlines()[-1]
