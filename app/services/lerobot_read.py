"""Read a LeRobot v3.0 dataset folder back into demonstrations (pyarrow only).

A dataset this studio wrote comes back whole (the float64 columns, the recorded
time and each episode's metadata). A dataset from elsewhere is read by its
features' names: the TCP pose from ``observation.state`` (or
``observation.state.end_effector``) with names ending in x, y, z, qw, qx, qy,
qz; the wrench from ``observation.wrench`` (or ``observation.force``) with
names ending in fx, fy, fz (tx, ty, tz: zero when absent); the time from
``timestamp``, else ``frame_index / fps``; ``action`` and the ``studio.*``
columns when present (see :func:`app.services.dataset_columns.demonstration_of`
for the defaults).

A folder that lacks any of these, or whose files do not read (a truncated
parquet file, a ``info.json`` that is not JSON), is one
:class:`~sim.InvalidDemonstration` naming the missing feature or the bad file
and what would serve; nothing is returned in part.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from app import limits
from app.services import demo_formats
from app.services.dataset_columns import BY_KEY, demonstration_of, read_metadata
from sim import Demonstration, InvalidDemonstration

__all__ = ["read_lerobot"]

#: Where a foreign dataset may keep what learning needs: feature keys tried in order.
_POSE_KEYS = ("observation.state", "observation.state.end_effector")
_WRENCH_KEYS = ("observation.wrench", "observation.force")
_POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")
_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


def _info(root: Path) -> dict[str, Any]:
    path = root / "meta" / "info.json"
    if not path.is_file():
        raise InvalidDemonstration(
            f"not a LeRobot dataset: {path} is missing (a v3.0 dataset folder has "
            "meta/info.json, meta/episodes/ and data/)"
        )
    try:
        info = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InvalidDemonstration(f"meta/info.json is not JSON: {exc}") from exc
    if not isinstance(info, dict) or not isinstance(info.get("features"), dict):
        raise InvalidDemonstration("meta/info.json must be an object with a 'features' object")
    version = str(info.get("codebase_version", "?"))
    if not version.startswith("v3."):
        raise InvalidDemonstration(
            f"meta/info.json says codebase_version {version!r}; this reads v3.0 datasets "
            "(convert v2.1 with LeRobot's convert_dataset_v21_to_v30)"
        )
    return info


def _suffix(name: object) -> str:
    return re.split(r"[._\s]", str(name))[-1].lower()


def _pick(
    feats: dict[str, Any], keys: tuple[str, ...], want: tuple[str, ...], need: int, what: str
) -> tuple[str, list[int | None]]:
    """The first feature of ``keys`` whose names end in the first ``need`` of ``want``:
    its key and, for each of ``want``, its element index (None: absent)."""
    seen = []
    for key in keys:
        ft = feats.get(key)
        if not isinstance(ft, dict):
            continue
        names = ft.get("names")
        if isinstance(names, dict):  # {"axes": [...]} as some datasets write it
            names = next(iter(names.values()), None)
        names = [_suffix(n) for n in names] if isinstance(names, list) else []
        seen.append(f"{key} {names}")
        where = [names.index(w) if w in names else None for w in want]
        if all(i is not None for i in where[:need]):
            return key, where
    found = f" (found: {'; '.join(seen)})" if seen else ""
    raise InvalidDemonstration(
        f"the dataset has no {what}{found}; learning needs it: a feature "
        f"{' or '.join(keys)} with names {', '.join(want[:need])} would serve"
    )


def _read_table(root: Path, rel: Path, columns: list[str] | None = None) -> pa.Table:
    try:
        return pq.read_table(root / rel, columns=columns)
    except (pa.ArrowException, OSError) as exc:
        raise InvalidDemonstration(
            f"{rel.as_posix()} is not a readable parquet file (truncated or corrupt?): {exc}"
        ) from exc


def _matrix(column: pa.ChunkedArray, width: int | None) -> np.ndarray:
    """A scalar or fixed/variable list column as (n, width) float64."""
    arr = column.combine_chunks()
    if (
        pa.types.is_list(arr.type)
        or pa.types.is_fixed_size_list(arr.type)
        or pa.types.is_large_list(arr.type)
    ):
        flat = arr.flatten().to_numpy(zero_copy_only=False).astype(np.float64)
        return flat.reshape(len(arr), -1)
    values = arr.to_numpy(zero_copy_only=False).astype(np.float64)
    return values.reshape(-1, 1 if width is None else width)


def _data(root: Path, wanted: set[str]) -> dict[str, np.ndarray]:
    files = sorted((root / "data").glob("chunk-*/file-*.parquet"))
    if not files:
        raise InvalidDemonstration(
            "the dataset has no data files (data/chunk-000/file-000.parquet and so on)"
        )
    tables = []
    for f in files:
        rel = f.relative_to(root)
        names = set(_schema(root, rel).names)
        if "episode_index" not in names:
            raise InvalidDemonstration(f"{rel.as_posix()} has no episode_index column")
        tables.append(_read_table(root, rel, sorted(wanted & names)))
    try:
        table = pa.concat_tables(tables, promote_options="default")
    except pa.ArrowException as exc:
        raise InvalidDemonstration(f"the data files disagree on their columns: {exc}") from exc
    return {name: _matrix(table.column(name), None) for name in table.column_names}


def _schema(root: Path, rel: Path) -> pa.Schema:
    try:
        return pq.read_schema(root / rel)
    except (pa.ArrowException, OSError) as exc:
        raise InvalidDemonstration(
            f"{rel.as_posix()} is not a readable parquet file (truncated or corrupt?): {exc}"
        ) from exc


def _episodes(root: Path) -> dict[int, dict[str, Any]]:
    """Per-episode metadata: ``{episode_index: {"tasks", "metadata"}}`` (empty without
    ``meta/episodes``)."""
    out: dict[int, dict[str, Any]] = {}
    for f in sorted((root / "meta" / "episodes").glob("chunk-*/file-*.parquet")):
        rel = f.relative_to(root)
        names = set(_schema(root, rel).names)
        keep = [c for c in ("episode_index", "tasks", "studio/metadata") if c in names]
        rows = _read_table(root, rel, keep).to_pylist()
        for row in rows:
            if "episode_index" in row:
                out[int(row["episode_index"])] = row
    return out


def read_lerobot(root: Path) -> list[Demonstration]:
    """Every episode of the LeRobot v3.0 dataset in folder ``root``, in episode order."""
    if not root.is_dir():
        raise InvalidDemonstration(f"{root} is not a LeRobot dataset folder")
    info = _info(root)
    feats: dict[str, Any] = info["features"]
    pose_key, pose_at = _pick(feats, _POSE_KEYS, _POSE, 7, "TCP pose")
    wrench_key, wrench_at = _pick(feats, _WRENCH_KEYS, _WRENCH, 3, "wrist force")
    fps = info.get("fps")
    fps = float(fps) if isinstance(fps, int | float) and fps > 0 else None
    if "timestamp" not in feats and fps is None:
        raise InvalidDemonstration(
            "the dataset has no time base: no timestamp feature and no fps in meta/info.json"
        )
    own = [k for k in BY_KEY if k in feats and not k.startswith("observation.")]
    if "action" in own and feats["action"].get("names") != list(BY_KEY["action"].names):
        own.remove("action")  # another tool's action is its own command (joints, deltas)
    wanted = {pose_key, wrench_key, "episode_index", "frame_index", "index", "timestamp", *own}
    data = _data(root, wanted)
    episodes = _episodes(root)
    ep = data["episode_index"][:, 0].astype(np.int64)
    order = np.lexsort((data["index"][:, 0] if "index" in data else np.arange(ep.size), ep))
    demos = []
    for e in np.unique(ep):
        rows = order[ep[order] == e]
        if rows.size > limits.MAX_SAMPLES:
            raise InvalidDemonstration(
                f"episode {e} has {rows.size} frames; at most {limits.MAX_SAMPLES} are accepted"
            )
        try:
            demos.append(_episode(data, rows, int(e), episodes.get(int(e), {}), fps, own,
                                  (pose_key, pose_at), (wrench_key, wrench_at)))  # fmt: skip
        except InvalidDemonstration as exc:
            raise InvalidDemonstration(f"episode {e}: {exc}") from None
    return demos


def _episode(
    data: dict[str, np.ndarray],
    rows: np.ndarray,
    e: int,
    row: dict[str, Any],
    fps: float | None,
    own: list[str],
    pose: tuple[str, list[int | None]],
    wrench: tuple[str, list[int | None]],
) -> Demonstration:
    """Episode ``e`` (its ``rows`` of ``data``; ``row``: its meta/episodes row) from the
    features ``pose`` and ``wrench`` (key, element index of each name) and ``own``."""
    (pose_key, pose_at), (wrench_key, wrench_at) = pose, wrench
    p, w = data[pose_key][rows], data[wrench_key][rows]
    torque = [w[:, i] if i is not None else np.zeros(rows.size) for i in wrench_at[3:]]
    cols = {
        "observation.state": np.column_stack([p[:, i] for i in pose_at]),
        "observation.wrench": np.column_stack([*(w[:, i] for i in wrench_at[:3]), *torque]),
    }
    for key in own:
        cols[key] = data[key][rows]
    if "studio.time" in cols:
        t = cols["studio.time"][:, 0]
    elif "timestamp" in data:
        t = data["timestamp"][rows, 0]
    else:
        assert fps is not None
        frame = data["frame_index"][rows, 0] if "frame_index" in data else np.arange(rows.size)
        t = frame / fps
    if "studio/metadata" in row and row["studio/metadata"]:
        meta = read_metadata(row["studio/metadata"], f"episode {e}'s studio/metadata")
    else:
        tasks = row.get("tasks") or []
        meta = {
            "source": "import",
            "success": False,
            "meta": {"imported_from": "lerobot", "episode_index": e, "tasks": list(tasks)},
        }
        if fps is not None:
            meta["rate"] = fps
    return demonstration_of(cols, t, demo_formats.check_metadata(meta))
