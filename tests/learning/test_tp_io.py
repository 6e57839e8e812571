"""Model files with task frames: round trip, corrupt frames, and plain files as before."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.model_io import load_model, model_from_bytes, model_to_bytes, save_model
from learning import Frame, InvalidModel, LearnConfig, LearnedModel, learn
from tests.learning.synthetic import insertion_demos
from tests.learning.synthetic_tp import tp_demos

#: The arrays a plain model file has always held (lfd-studio-model/1).
PLAIN_ARRAYS = {
    "t", "position", "position_cov", "force", "force_cov", "gmm_weights", "gmm_means",
    "gmm_covariances", "aligned_t", "aligned_position", "aligned_force", "phase_bounds",
    "phase_times", "norm_centre", "norm_scale",
}  # fmt: skip
NEW = {
    "start": Frame.planar(0.37, -0.01, 0.1, z=0.31),
    "jack": Frame.planar(0.52, 0.03, -0.2, z=0.1),
}


@pytest.fixture(scope="module")
def tp_model() -> LearnedModel:
    demos = tp_demos(4, seed=6)
    return learn(demos, config=LearnConfig(components=8), frames=[d.frames for d in demos])


def test_round_trip_keeps_frames_and_predictions(tp_model: LearnedModel, tmp_path: Path) -> None:
    back = load_model(save_model(tp_model, tmp_path / "tp.npz"))
    assert back.frame_names == ("start", "jack") and back.task is not None
    assert back.task.align == "jack" and back.metadata() == tp_model.metadata()
    for k, v in tp_model.to_arrays().items():
        np.testing.assert_array_equal(back.to_arrays()[k], v)
    assert {"tp_weights", "tp_means", "tp_covariances", "tp_orientation"} <= set(back.to_arrays())
    t = np.linspace(0, tp_model.duration, 200)
    for a, b in zip(back.predict(t, NEW), tp_model.predict(t, NEW), strict=True):
        np.testing.assert_array_equal(a, b)
    moved = back.at(NEW)
    again = model_from_bytes(model_to_bytes(moved))  # a moved model remembers where it is
    assert again.task is not None
    np.testing.assert_array_equal(again.task.situation[1].origin, NEW["jack"].origin)
    np.testing.assert_array_equal(again.predict(again.t).position, moved.position)


def test_corrupt_frame_arrays_are_refused(tp_model: LearnedModel) -> None:
    meta = tp_model.metadata()
    arrays = tp_model.to_arrays()
    del arrays["tp_means"]
    with pytest.raises(InvalidModel, match="missing array tp_means"):
        LearnedModel.from_arrays(arrays, meta)
    arrays = tp_model.to_arrays()
    arrays["tp_covariances"] = arrays["tp_covariances"][:, :3]
    with pytest.raises(InvalidModel, match="tp_covariances"):
        LearnedModel.from_arrays(arrays, meta)
    arrays = tp_model.to_arrays()
    arrays["tp_situation_rotations"] = arrays["tp_situation_rotations"] * 2.0
    with pytest.raises(InvalidModel, match="proper rotation"):
        LearnedModel.from_arrays(arrays, meta)
    with pytest.raises(InvalidModel, match="distinct and include"):
        LearnedModel.from_arrays(
            tp_model.to_arrays(), {**meta, "task_frames": {"names": ["a", "b"], "align": "jack"}}
        )
    with pytest.raises(InvalidModel, match="non-empty list"):
        LearnedModel.from_arrays(tp_model.to_arrays(), {**meta, "task_frames": {"names": []}})


def _npz(arrays: dict[str, np.ndarray], metadata: dict[str, object]) -> bytes:
    buf = io.BytesIO()
    payload: dict[str, Any] = {**arrays, "metadata": np.array(json.dumps(metadata))}
    np.savez(buf, **payload)
    return buf.getvalue()


def test_plain_files_load_as_before(tp_model: LearnedModel) -> None:
    plain = learn(insertion_demos(3, seed=2), config=LearnConfig(clusters=5, components=6))
    assert set(plain.to_arrays()) == PLAIN_ARRAYS and "task_frames" not in plain.metadata()
    # a file from before frames existed: no new config keys, only the plain arrays
    meta = plain.metadata()
    meta["config"] = {k: v for k, v in meta["config"].items() if k != "tp_gmm_init"}
    old = model_from_bytes(_npz(plain.to_arrays(), meta))
    assert old.task is None and old.frame_names == () and old.taught_frames == []
    np.testing.assert_array_equal(old.predict(old.t).position, plain.position)
    # a reader that ignores the frames sees a TP model as a plain one at its situation
    arrays = {k: v for k, v in tp_model.to_arrays().items() if k in PLAIN_ARRAYS}
    meta = {k: v for k, v in tp_model.metadata().items() if k != "task_frames"}
    flat = model_from_bytes(_npz(arrays, meta))
    assert flat.task is None
    np.testing.assert_array_equal(flat.predict(flat.t).position, tp_model.position)


def test_bench_learn_reports_the_tp_figures() -> None:
    """The figures exist and are JSON (their budgets belong to ``bench learn``, not here)."""
    from app.commands.bench_learn import _bench_tp

    out: dict[str, Any] = {}
    _bench_tp(out)
    assert out["tp_components"] == 12
    assert out["tp_predict_1k_2frames_ms"] > 0 and out["tp_learn_6x1k_s"] > 0
    json.dumps(out)
