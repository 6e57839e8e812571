"""Long CLI work shows its progress as tqdm bars on stderr, and nothing under ``--json``."""

from __future__ import annotations

import io
import json

from app.cli import main
from app.commands._progress import Progress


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


def test_demo_synth_shows_a_bar_and_is_quiet_under_json(tmp_path, capsys):
    assert main(["demo", "synth", "--count", "1", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "demonstrations: 100%|" in err and "1/1 [" in err, err
    assert "demo_000.npz: seed 0" in err  # each finished demonstration, above the bar
    assert main(["demo", "synth", "--count", "1", "--json", "--out", str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert json.loads(captured.out)["count"] == 1
