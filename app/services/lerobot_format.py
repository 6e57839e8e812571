"""Demonstrations as a LeRobot dataset, format v3.0, written with pyarrow (no torch).

The layout (the one ``LeRobotDataset`` v3.0 reads)::

    meta/info.json                            codebase_version "v3.0", fps, features, paths
    meta/stats.json                           min, max, mean, std, count per feature
    meta/tasks.parquet                        task_index, task (the pandas index)
    meta/episodes/chunk-000/file-000.parquet  one row per episode: length, tasks, the
                                              frame range, its data file, per-episode stats
    data/chunk-000/file-000.parquet           one row per frame

Per frame: ``timestamp`` (float32, ``frame_index / fps`` [s]), ``frame_index``,
``episode_index``, ``index``, ``task_index`` (int64), and the named float64
columns of :data:`app.services.dataset_columns.COLUMNS` (``observation.state``,
``observation.wrench``, ``action``, ``studio.*``). Vectors are fixed-size
lists (a ``datasets.Sequence`` of that length), width-1 columns plain scalars,
as LeRobot's ``(1,)`` shapes are.

Frames are on one grid of ``fps`` per second; a demonstration recorded at
another rate is resampled (:func:`~app.services.dataset_columns.resample`),
and ``info.json``'s ``studio`` block lists the recorded rates and which
episodes were resampled. Each episode row keeps the demonstration's own
metadata (``studio/metadata``, JSON) so that importing gives it back whole.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from app.services.dataset_columns import COLUMNS, columns_of, metadata_json, resample, task_text
from sim import Demonstration, InvalidDemonstration

__all__ = ["CODEBASE_VERSION", "DATA_PATH", "EPISODES_PATH", "choose_fps", "write_lerobot"]

CODEBASE_VERSION = "v3.0"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
#: LeRobot's standard per-frame columns: name -> dtype.
INDEX_COLUMNS = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
ROBOT_TYPE = "franka_panda"
_STATS = ("min", "max", "mean", "std")


def choose_fps(demos: Sequence[Demonstration], fps: float | None) -> int:
    """The dataset's frame rate: ``fps`` when given, else the demonstrations' common
    recording rate. LeRobot's ``fps`` is an integer number of frames per second."""
    if fps is None:
        rates = sorted({float(d.rate) for d in demos})
        if len(rates) != 1 or rates[0] != round(rates[0]):
            raise InvalidDemonstration(
                f"the demonstrations are recorded at {', '.join(f'{r:g}' for r in rates)} Hz; "
                "give the dataset's frame rate (an integer, --fps) to resample them to"
            )
        fps = rates[0]
    if not (math.isfinite(fps) and fps == round(fps) and 1 <= fps <= 1000):
        raise InvalidDemonstration(f"fps must be an integer within [1, 1000], got {fps:g}")
    return int(fps)


def features() -> dict[str, dict[str, Any]]:
    """``info.json``'s ``features``: dtype, shape and names of every per-frame column."""
    out: dict[str, dict[str, Any]] = {
        k: {"dtype": dtype, "shape": [1], "names": None} for k, dtype in INDEX_COLUMNS.items()
    }
    for c in COLUMNS:
        out[c.key] = {"dtype": "float64", "shape": [c.width], "names": list(c.names)}
    return out


def _arrow(values: np.ndarray, dtype: str) -> pa.Array:
    """(n,) or (n, 1) values as a scalar column, (n, w) as a fixed-size list column."""
    if values.ndim == 1 or values.shape[1] == 1:
        return pa.array(values.reshape(-1).astype(dtype))
    flat = pa.array(values.astype(dtype).reshape(-1))
    return pa.FixedSizeListArray.from_arrays(flat, int(values.shape[1]))


def _stats(values: np.ndarray) -> dict[str, list[Any]]:
    """LeRobot's per-feature statistics of (n, w) values, element-wise."""
    v = values.reshape(values.shape[0], -1).astype(np.float64)
    return {
        "min": v.min(axis=0).tolist(),
        "max": v.max(axis=0).tolist(),
        "mean": v.mean(axis=0).tolist(),
        "std": v.std(axis=0).tolist(),
        "count": [int(v.shape[0])],
    }


def _merge_stats(parts: list[dict[str, list[Any]]]) -> dict[str, list[Any]]:
    """Statistics of the union of episodes (pooled mean and variance)."""
    counts = np.array([p["count"][0] for p in parts], dtype=np.float64)
    means = np.array([p["mean"] for p in parts])
    mean = (counts[:, None] * means).sum(axis=0) / counts.sum()
    var = (counts[:, None] * (np.array([p["std"] for p in parts]) ** 2 + (means - mean) ** 2)).sum(
        axis=0
    ) / counts.sum()
    return {
        "min": np.min([p["min"] for p in parts], axis=0).tolist(),
        "max": np.max([p["max"] for p in parts], axis=0).tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(var).tolist(),
        "count": [int(counts.sum())],
    }


def _frames(
    demos: Sequence[Demonstration], fps: int, tasks: dict[str, int]
) -> list[dict[str, np.ndarray]]:
    """Each episode's per-frame columns, ``{key: (n, width)}``."""
    per_episode: list[dict[str, np.ndarray]] = []
    start = 0
    for e, demo in enumerate(demos):
        n = demo.samples
        k = np.arange(n)
        cols: dict[str, np.ndarray] = {
            "timestamp": (k / fps).reshape(n, 1),
            "frame_index": k.reshape(n, 1),
            "episode_index": np.full((n, 1), e),
            "index": (start + k).reshape(n, 1),
            "task_index": np.full((n, 1), tasks[task_text(demo)]),
            **columns_of(demo),
        }
        per_episode.append(cols)
        start += n
    return per_episode


def _write_tasks(root: Path, tasks: dict[str, int]) -> None:
    """``meta/tasks.parquet``: ``task_index`` with the task text as the pandas index, so
    ``pandas.read_parquet`` gives the table LeRobot keeps (``tasks.loc[text].task_index``)."""
    names = sorted(tasks, key=tasks.__getitem__)
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
             "numpy_type": "int64", "metadata": None},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
             "numpy_type": "object", "metadata": None},
        ],
        "creator": {"library": "lfd-studio", "version": "0.1.0"},
        "pandas_version": "2.0.0",
    }  # fmt: skip
    table = pa.table(
        {"task_index": pa.array([tasks[n] for n in names], pa.int64()), "task": pa.array(names)}
    ).replace_schema_metadata({"pandas": json.dumps(pandas_meta)})
    pq.write_table(table, root / "meta" / "tasks.parquet")


def write_lerobot(
    demos: Sequence[Demonstration], root: Path, *, fps: float | None = None
) -> dict[str, Any]:
    """Write ``demos`` (one episode each, in order) as a LeRobot v3.0 dataset in the
    folder ``root`` (created; it should be empty). Returns ``{"fps", "episodes",
    "frames", "resampled"}`` (``resampled``: the episodes put on the ``fps`` grid)."""
    if not demos:
        raise InvalidDemonstration("there are no demonstrations to export")
    rate = choose_fps(demos, fps)
    grid = [resample(d, rate) for d in demos]
    resampled = [e for e, (a, b) in enumerate(zip(demos, grid, strict=True)) if a is not b]
    tasks: dict[str, int] = {}
    for d in grid:
        tasks.setdefault(task_text(d), len(tasks))
    per_episode = _frames(grid, rate, tasks)
    feats = features()
    (root / "meta" / "episodes" / "chunk-000").mkdir(parents=True, exist_ok=True)
    (root / "data" / "chunk-000").mkdir(parents=True, exist_ok=True)
    data = {
        key: _arrow(np.concatenate([ep[key] for ep in per_episode]), ft["dtype"])
        for key, ft in feats.items()
    }
    pq.write_table(pa.table(data), root / DATA_PATH.format(chunk_index=0, file_index=0))
    ep_stats = [{key: _stats(ep[key]) for key in feats} for ep in per_episode]
    _write_episodes(root, grid, demos, ep_stats)
    _write_tasks(root, tasks)
    stats = {key: _merge_stats([s[key] for s in ep_stats]) for key in feats}
    (root / "meta" / "stats.json").write_text(json.dumps(stats, indent=1))
    frames = sum(d.samples for d in grid)
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": ROBOT_TYPE,
        "total_episodes": len(grid),
        "total_frames": frames,
        "total_tasks": len(tasks),
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": rate,
        "splits": {"train": f"0:{len(grid)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": feats,
        "studio": {
            "format": "lfd-studio.lerobot/1",
            "recorded_rates_hz": sorted({float(d.rate) for d in demos}),
            "resampled_episodes": resampled,
            "resampling": "linear; quaternion normalised; latch held (see docs/formats.md)",
            "units": {c.key: c.unit for c in COLUMNS},
        },
    }
    (root / "meta" / "info.json").write_text(json.dumps(info, indent=2))
    return {"fps": rate, "episodes": len(grid), "frames": frames, "resampled": resampled}


def _write_episodes(
    root: Path,
    grid: Sequence[Demonstration],
    recorded: Sequence[Demonstration],
    ep_stats: list[dict[str, dict[str, list[Any]]]],
) -> None:
    """``meta/episodes/chunk-000/file-000.parquet``: one row per episode."""
    lengths = np.array([d.samples for d in grid], dtype=np.int64)
    ends = np.cumsum(lengths)
    n = len(grid)
    cols: dict[str, pa.Array] = {
        "episode_index": pa.array(np.arange(n, dtype=np.int64)),
        "tasks": pa.array([[task_text(d)] for d in grid], pa.list_(pa.string())),
        "length": pa.array(lengths),
        "data/chunk_index": pa.array(np.zeros(n, dtype=np.int64)),
        "data/file_index": pa.array(np.zeros(n, dtype=np.int64)),
        "dataset_from_index": pa.array(ends - lengths),
        "dataset_to_index": pa.array(ends),
        "meta/episodes/chunk_index": pa.array(np.zeros(n, dtype=np.int64)),
        "meta/episodes/file_index": pa.array(np.zeros(n, dtype=np.int64)),
        "studio/success": pa.array([bool(d.success) for d in grid]),
        "studio/recorded_rate_hz": pa.array([float(d.rate) for d in recorded]),
        "studio/metadata": pa.array([metadata_json(d) for d in grid]),
    }
    for key in ep_stats[0]:
        for stat in (*_STATS, "count"):
            kind = pa.int64() if stat == "count" else pa.float64()
            cols[f"stats/{key}/{stat}"] = pa.array([s[key][stat] for s in ep_stats], pa.list_(kind))
    pq.write_table(pa.table(cols), root / EPISODES_PATH.format(chunk_index=0, file_index=0))
