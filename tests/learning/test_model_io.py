"""Model files: save/load round trip and clear errors for missing or corrupt files."""

from __future__ import annotations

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
