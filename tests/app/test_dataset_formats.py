"""LeRobot v3.0 and robomimic HDF5 files: the published layouts, exact round trips, the
same learned model, resampling, and refusals that name what is missing.

The LeRobot dataset is read with pyarrow (and pandas for ``meta/tasks.parquet``,
as LeRobot reads it) against the v3.0 layout, feature by feature. The
``lerobot-dataset`` package cannot serve as the reader here: every module of its
``datasets`` package imports torch and torchvision at import time. The HDF5 file
is read with h5py the way robomimic's ``get_dataset_info.py`` reads it.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import mujoco
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from app.services import datasets
from learning import LearnConfig, learn
from sim import Demonstration, FixturePose, InvalidDemonstration, synthesize_many

FIELDS = ("t", "position", "orientation", "force", "torque", "handle", "fixture", "depth", "latch")


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    """Three scripted demonstrations at 100 Hz, the third at a moved, turned jack."""
    poses = [FixturePose(), FixturePose(), FixturePose.from_mm_deg(12.0, -6.0, 8.0)]
    return synthesize_many(3, seed=40, fixture_poses=poses)


def assert_same(a: Demonstration, b: Demonstration) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype == np.float64 and np.array_equal(x, y), name
    assert a.metadata() == b.metadata()


@pytest.fixture(scope="module")
def lerobot(demos, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("lerobot") / "ds"
    summary = datasets.export_to(demos, "lerobot", out)
    assert summary["fps"] == 100 and summary["resampled"] == []
    return out


def test_lerobot_v3_layout_read_with_pyarrow(lerobot, demos):
    info = json.loads((lerobot / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 100
    total = sum(d.samples for d in demos)
    assert info["total_episodes"] == 3 and info["total_frames"] == total
    assert info["splits"] == {"train": "0:3"} and info["video_path"] is None
    data_file = lerobot / info["data_path"].format(chunk_index=0, file_index=0)
    assert data_file == lerobot / "data" / "chunk-000" / "file-000.parquet"
    table = pq.read_table(data_file)
    feats = info["features"]
    assert set(table.column_names) == set(feats)
    for key, ft in feats.items():
        typ = table.schema.field(key).type
        if ft["shape"] == [1]:
            assert str(typ) == {"float32": "float", "float64": "double"}.get(
                ft["dtype"], ft["dtype"]
            )
        else:
            assert pa.types.is_fixed_size_list(typ), key
            assert typ.list_size == ft["shape"][0] == len(ft["names"]), key
            assert str(typ.value_type) == "double" and ft["dtype"] == "float64", key
    assert feats["observation.state"]["names"] == ["x", "y", "z", "qw", "qx", "qy", "qz"]
    assert feats["observation.wrench"]["names"] == ["fx", "fy", "fz", "tx", "ty", "tz"]
    assert feats["action"]["names"] == ["target_x", "target_y", "target_z"]
    for key in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        assert feats[key]["shape"] == [1] and feats[key]["names"] is None
    cols = table.to_pydict()
    assert cols["index"] == list(range(total))
    ep = np.array(cols["episode_index"])
    frame = np.array(cols["frame_index"])
    assert np.array_equal(np.bincount(ep), [d.samples for d in demos])
    assert np.array_equal(frame[ep == 2], np.arange(demos[2].samples))
    stamp = np.array(cols["timestamp"], dtype=np.float32)
    assert np.array_equal(stamp, (frame / 100).astype(np.float32))
    wrench = np.array(cols["observation.wrench"])[ep == 1]
    assert np.array_equal(wrench, np.hstack([demos[1].force, demos[1].torque]))
    jack = np.array(cols["studio.jack_pose"])[ep == 2]
    assert np.allclose(jack, [0.012, -0.006, np.radians(8.0)])


def test_lerobot_episodes_tasks_and_stats(lerobot, demos):
    episodes = pq.read_table(lerobot / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    rows = episodes.to_pylist()
    lengths = [d.samples for d in demos]
    assert [r["episode_index"] for r in rows] == [0, 1, 2]
    assert [r["length"] for r in rows] == lengths
    assert [r["dataset_from_index"] for r in rows] == [0, lengths[0], lengths[0] + lengths[1]]
    assert [r["dataset_to_index"] for r in rows] == list(np.cumsum(lengths))
    for r in rows:
        assert r["data/chunk_index"] == r["data/file_index"] == 0
        assert r["meta/episodes/chunk_index"] == r["meta/episodes/file_index"] == 0
        assert r["studio/success"] is True and r["tasks"][0].startswith("rj45: insert")
        assert r["stats/observation.wrench/count"] == [r["length"]]
        assert len(r["stats/observation.state/mean"]) == 7
    tasks = pd.read_parquet(lerobot / "meta" / "tasks.parquet")  # as LeRobot loads it
    assert int(tasks.loc[rows[0]["tasks"][0]].task_index) == 0
    stats = json.loads((lerobot / "meta" / "stats.json").read_text())
    info = json.loads((lerobot / "meta" / "info.json").read_text())
    assert set(stats) == set(info["features"])
    force = np.vstack([d.force for d in demos])
    assert np.allclose(stats["observation.wrench"]["mean"][:3], force.mean(axis=0))
    assert np.allclose(stats["observation.wrench"]["std"][:3], force.std(axis=0))
    assert stats["observation.wrench"]["max"][2] == pytest.approx(force[:, 2].max())
    assert stats["index"]["count"] == [sum(lengths)]


def test_lerobot_round_trip_is_exact(lerobot, demos):
    back = datasets.read_from(lerobot, "lerobot")
    assert len(back) == 3
    for a, b in zip(demos, back, strict=True):
        assert_same(a, b)


@pytest.fixture(scope="module")
def robomimic(demos, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("robomimic") / "demos.hdf5"
    summary = datasets.export_to(demos, "robomimic", out)
    assert summary == {**summary, "episodes": 3, "train": 2, "valid": 1}
    return out


def _group(f: h5py.File | h5py.Group, path: str) -> h5py.Group:
    item = f[path]
    assert isinstance(item, h5py.Group), path
    return item


def _read(f: h5py.File | h5py.Group, path: str) -> np.ndarray:
    item = f[path]
    assert isinstance(item, h5py.Dataset), path
    return np.asarray(item[()])


def test_robomimic_layout_as_get_dataset_info_reads_it(robomimic, demos):
    with h5py.File(robomimic, "r") as f:
        data = _group(f, "data")
        names = sorted(data.keys())
        order = [names[i] for i in np.argsort([int(n[5:]) for n in names])]
        assert order == ["demo_0", "demo_1", "demo_2"]
        masks = {
            k: sorted(x.decode("utf-8") for x in _read(f, f"mask/{k}")) for k in _group(f, "mask")
        }
        assert masks == {"train": ["demo_0", "demo_1"], "valid": ["demo_2"]}
        actions = [_read(data, f"{n}/actions") for n in order]
        assert [a.shape[0] for a in actions] == [d.samples for d in demos]
        assert data.attrs["total"] == sum(d.samples for d in demos)
        low, high = min(a.min() for a in actions), max(a.max() for a in actions)
        assert -1.0 <= low and high <= 1.0  # get_dataset_info raises outside [-1, 1]
        env = json.loads(str(data.attrs["env_args"]))
        assert env["env_name"] and env["type"] == 2 and env["env_kwargs"]["control_freq"] == 100
        g = _group(data, "demo_2")
        n = demos[2].samples
        assert g.attrs["num_samples"] == n
        shapes = {k: _read(g, f"obs/{k}").shape for k in _group(g, "obs")}
        assert shapes["tcp_pose"] == (n, 7) and shapes["wrench"] == (n, 6)
        assert shapes["jack_pose"] == (n, 3) and shapes["latch_engaged"] == (n, 1)
        assert np.array_equal(_read(g, "obs/wrench")[:, 3:], demos[2].torque)
        assert _read(g, "rewards")[-1] == 1.0 and _read(g, "dones").sum() == 1
        model = mujoco.MjModel.from_xml_string(str(g.attrs["model_file"]))
        assert model.ntext == 1  # the cell's geometry rides along as custom text


def test_robomimic_round_trip_is_exact(robomimic, demos):
    back = datasets.read_from(robomimic, "robomimic")
    for a, b in zip(demos, back, strict=True):
        assert_same(a, b)


def test_imported_demonstrations_learn_the_same_model(lerobot, robomimic, demos):
    config = LearnConfig(clusters=6, components=8)
    original = learn(demos, config=config).to_arrays()
    for imported in (
        datasets.read_from(lerobot, "lerobot"),
        datasets.read_from(robomimic, "robomimic"),
    ):
        model = learn(imported, config=config).to_arrays()
        assert model.keys() == original.keys()
        for key, value in original.items():
            np.testing.assert_allclose(model[key], value, rtol=0, atol=1e-6, err_msg=key)


def test_lerobot_resamples_to_a_stated_fps(demos, tmp_path):
    out = tmp_path / "ds30"
    summary = datasets.export_to(demos[:2], "lerobot", out, fps=30)
    assert summary["fps"] == 30 and summary["resampled"] == [0, 1]
    info = json.loads((out / "meta" / "info.json").read_text())
    assert info["fps"] == 30 and info["studio"]["recorded_rates_hz"] == [100.0]
    assert info["studio"]["resampled_episodes"] == [0, 1]
    back = datasets.read_from(out, "lerobot")
    for a, b in zip(demos, back, strict=False):
        assert b.rate == 30.0 and b.meta["resampled_from_hz"] == 100.0
        assert np.allclose(np.diff(b.t), 1 / 30) and b.t[-1] <= a.t[-1]
        assert set(np.unique(b.latch)) <= {0.0, 1.0}
        assert np.allclose(np.linalg.norm(b.orientation, axis=1), 1.0)
        every_third = np.interp(b.t[::10], a.t, a.position[:, 2])
        assert np.allclose(b.position[::10, 2], every_third)


def test_export_refuses_a_used_destination(demos, tmp_path):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="exists"):
        datasets.export_to(demos, "lerobot", tmp_path / "taken")
    assert [p.name for p in (tmp_path / "taken").iterdir()] == ["keep.txt"]


def _lerobot_copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_truncated_parquet_is_refused_by_name(lerobot, tmp_path):
    ds = _lerobot_copy(lerobot, tmp_path / "cut")
    data = ds / "data" / "chunk-000" / "file-000.parquet"
    data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])
    with pytest.raises(InvalidDemonstration, match=r"data/chunk-000/file-000.parquet is not a"):
        datasets.read_from(ds, "lerobot")


def test_dataset_without_wrench_is_refused_naming_it(lerobot, tmp_path):
    ds = _lerobot_copy(lerobot, tmp_path / "nowrench")
    info_path = ds / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    del info["features"]["observation.wrench"]
    info_path.write_text(json.dumps(info))
    data = ds / "data" / "chunk-000" / "file-000.parquet"
    pq.write_table(pq.read_table(data).drop_columns(["observation.wrench"]), data)
    with pytest.raises(InvalidDemonstration, match="no wrist force.*observation.wrench"):
        datasets.read_from(ds, "lerobot")


def test_hdf5_without_data_and_without_wrench_are_refused(robomimic, tmp_path):
    empty = tmp_path / "empty.hdf5"
    with h5py.File(empty, "w") as f:
        f.create_group("mask")
    with pytest.raises(InvalidDemonstration, match="no 'data' group"):
        datasets.read_from(empty, "robomimic")
    nowrench = tmp_path / "nowrench.hdf5"
    nowrench.write_bytes(robomimic.read_bytes())
    with h5py.File(nowrench, "a") as f:
        del f["data/demo_1/obs/wrench"]
    with pytest.raises(InvalidDemonstration, match="data/demo_1: no wrist force"):
        datasets.read_from(nowrench, "robomimic")
    with pytest.raises(InvalidDemonstration, match="not a readable HDF5"):
        datasets.read_bytes(robomimic.read_bytes()[:5000], "robomimic")


def test_a_robosuite_style_file_imports(demos, tmp_path):
    """Another tool's file: robosuite's eef keys (quaternion xyzw), its own 7-d actions,
    no time dataset but a control_freq."""
    path = tmp_path / "robosuite.hdf5"
    d = demos[0]
    with h5py.File(path, "w") as f:
        g = f.create_group("data/demo_7")
        g.attrs["num_samples"] = d.samples
        g["obs/robot0_eef_pos"] = d.position
        g["obs/robot0_eef_quat"] = d.orientation[:, [1, 2, 3, 0]]
        g["obs/robot0_eef_force"] = d.force
        g["actions"] = np.zeros((d.samples, 7))
        f["data"].attrs["env_args"] = json.dumps(
            {"env_name": "Lift", "type": 1, "env_kwargs": {"control_freq": 20}}
        )
    (back,) = datasets.read_from(path, "robomimic")
    assert back.rate == 20.0 and back.source == "import"
    assert np.array_equal(back.orientation, d.orientation)
    assert np.array_equal(back.handle, d.position) and not back.torque.any()
    assert back.meta["env_name"] == "Lift" and np.allclose(back.t[1], 0.05)
