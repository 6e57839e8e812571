"""Model files: save/load round trip and clear errors for missing or corrupt files."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from app.model_io import ModelNotFound, load_model, model_to_bytes, save_model
from learning import InvalidModel, LearnConfig, LearnedModel, learn
from tests.learning.synthetic import insertion_demos


@pytest.fixture(scope="module")
def model() -> LearnedModel:
    return learn(insertion_demos(3, seed=7), config=LearnConfig(clusters=5, components=6))


def test_save_load_round_trip(model: LearnedModel, tmp_path: Path) -> None:
    path = save_model(model, tmp_path / "sub" / "model.npz")
    back = load_model(path)
    for k, v in model.to_arrays().items():
        np.testing.assert_array_equal(back.to_arrays()[k], v)
    assert back.metadata() == model.metadata()
    with np.load(path, allow_pickle=False) as z:
        assert "metadata" in z.files and "position" in z.files
    assert not list(path.parent.glob(".*tmp")), "no temporary file left behind"


def test_missing_and_corrupt_files(model: LearnedModel, tmp_path: Path) -> None:
    with pytest.raises(ModelNotFound, match="no model file"):
        load_model(tmp_path / "nope.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InvalidModel, match="not a readable model"):
        load_model(junk)
    no_meta = tmp_path / "arrays.npz"
    np.savez(no_meta, t=np.zeros(3))
    with pytest.raises(InvalidModel, match="no 'metadata'"):
        load_model(no_meta)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(model_to_bytes(model)[:5000])
    with pytest.raises(InvalidModel):
        load_model(truncated)
    arrays = model.to_arrays()
    del arrays["force_cov"]
    with pytest.raises(InvalidModel, match="missing arrays \\['force_cov'\\]"):
        LearnedModel.from_arrays(arrays, model.metadata())
    arrays = model.to_arrays()
    arrays["position"] = arrays["position"][:, :2]
    with pytest.raises(InvalidModel, match="position has shape"):
        LearnedModel.from_arrays(arrays, model.metadata())
    with pytest.raises(InvalidModel, match="format"):
        LearnedModel.from_arrays(model.to_arrays(), {"format": "other"})


def test_learn_command_writes_a_loadable_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demonstration = pytest.importorskip("sim.teaching.demonstration")
    from app.commands import learn as learn_cmd

    folder = tmp_path / "demos"
    folder.mkdir()
    for k, d in enumerate(insertion_demos(3, seed=11)):
        n = len(d.t)
        demonstration.Demonstration(
            t=d.t, position=d.position, orientation=np.tile([1.0, 0, 0, 0], (n, 1)),
            force=d.force, torque=np.zeros((n, 3)), handle=d.position, fixture=np.zeros(n),
            depth=np.zeros(n), latch=np.zeros(n), rate=100.0, complete=k != 2,
        ).save(folder / f"demo_{k:03d}.npz")  # fmt: skip
    out = tmp_path / "model.npz"
    args = argparse.Namespace(demos=str(folder), clusters=4, components=5, out=str(out), json=True)
    assert learn_cmd.main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_demos"] == 2 and summary["skipped"] == ["demo_002.npz"]
    assert summary["out"] == str(out) and summary["clusters"] == 4 and summary["components"] == 5
    assert set(summary["timings_s"]) >= {"load", "segmentation", "dtw", "gmm", "gmr", "save"}
    model = load_model(out)
    assert model.config.clusters == 4 and model.demos == 2
    with pytest.raises(FileNotFoundError, match="does not exist"):
        learn_cmd.main(argparse.Namespace(**{**vars(args), "demos": str(tmp_path / "none")}))
