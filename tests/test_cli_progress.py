"""Long CLI work shows its progress as tqdm bars on stderr, and nothing under ``--json``."""

from __future__ import annotations

import io
import json

from app.commands._progress import Progress
from tests.support import run_main


def test_progress_draws_one_bar_per_label_in_turn_and_nothing_when_quiet():
    out = io.StringIO()
    with Progress(False, file=out) as bars:
        bars("segmentation", 0.5)
        bars("segmentation", 1.0)
        bars("dtw", 1.0)
    text = out.getvalue()
    assert "segmentation 100%|" in text and "dtw 100%|" in text
    assert text.index("segmentation 100%") < text.index("dtw ")  # closed before the next
    quiet = io.StringIO()
    with Progress(True, file=quiet) as bars:
        bars.start("dtw")
        bars("dtw", 1.0)
        bars.advance("dtw")
        bars.write("a line")
    assert quiet.getvalue() == ""


def test_demo_synth_shows_a_bar_and_is_quiet_under_json(tmp_path):
    code, _, err = run_main("demo", "synth", "--count", "1", "--out", str(tmp_path / "a"))
    assert code == 0
    assert "demonstrations: 100%|" in err and "1/1 [" in err, err
    assert "demo_000.npz: seed 0" in err  # each finished demonstration, above the bar
    captured = run_main("demo", "synth", "--count", "1", "--json", "--out", str(tmp_path / "b"))
    assert captured.returncode == 0
    assert captured.stderr == ""
    assert json.loads(captured.stdout)["count"] == 1
