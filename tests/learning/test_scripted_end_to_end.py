"""Learning on six scripted demonstrations from the real cell (the paper's setting)."""

from __future__ import annotations

import json

import numpy as np

from sim import Cell
from tests.support import run_main


def test_reference_goes_from_above_the_jack_to_full_depth(learned_model):
    cell = Cell()
    mouth = cell.mouth_position()
    p = learned_model.position
    assert p[0, 2] - mouth[2] > 0.04  # starts above the jack (home is 60 mm above the mouth)
    assert np.linalg.norm(p[0, :2] - mouth[:2]) < 0.003
    depth_end = mouth[2] - p[-1, 2]
    assert depth_end >= cell.geometry.depth - 0.001  # ends at full depth
    assert np.linalg.norm(p[-1, :2] - mouth[:2]) < 0.0005


def test_reference_stays_in_the_demonstrations_envelope(scripted_demos, learned_model):
    """Inside the region the demonstrations sweep: at each height the reference's x and
    y lie within the demonstrations' x and y there, and its height within theirs
    (0.5 mm margin). GMR smooths in time, so the check is in space, not per time."""
    pts = np.concatenate([d.position for d in scripted_demos])
    margin = 0.0005
    ref = learned_model.position[::10]
    assert pts[:, 2].min() - margin <= ref[:, 2].min()
    assert ref[:, 2].max() <= pts[:, 2].max() + margin
    for p in ref:
        near = np.abs(pts[:, 2] - p[2]) < 0.001
        assert near.any()
        lo, hi = pts[near, :2].min(axis=0), pts[near, :2].max(axis=0)
        assert np.all(p[:2] >= lo - margin) and np.all(p[:2] <= hi + margin), p


def test_reference_is_smoother_than_every_raw_demonstration(learned_model):
    q = learned_model.quality
    assert q["reference_smoother_than_all"]
    assert all(q["rms_jerk_reference"] < j for j in q["rms_jerk_demos"])


def test_covariance_narrows_near_the_jack(learned_model):
    """The paper's Figure 3: the tube is tightest close to the connector."""
    cell = Cell()
    mouth = cell.mouth_position()
    height = learned_model.position[:, 2] - mouth[2]
    spread = np.sqrt(np.trace(learned_model.position_cov, axis1=1, axis2=2))
    far = spread[height > 0.03].mean()
    near = spread[(height < 0.005)].mean()
    assert near < 0.5 * far


def test_learn_cli_on_demo_synth_output(tmp_path):
    demos = tmp_path / "demos"
    argv = ["demo", "synth", "--count", "3", "--seed", "4", "--out", str(demos), "--json"]
    assert run_main(*argv).returncode == 0
    out = tmp_path / "model.npz"
    code, text, _ = run_main(
        "learn",
        "--demos",
        str(demos),
        "--clusters",
        "6",
        "--components",
        "8",
        "--out",
        str(out),
        "--json",
    )
    assert code == 0
    summary = json.loads(text)
    assert summary["n_demos"] == 3 and summary["clusters"] == 6 and summary["components"] == 8
    assert out.is_file()
    code, _, err = run_main("learn", "--demos", str(tmp_path / "missing"), "--out", str(out))
    assert code == 2
    assert "does not exist" in err
