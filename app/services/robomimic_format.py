"""Demonstrations as a robomimic HDF5 file (h5py), and back.

The layout (the one robomimic's ``get_dataset_info.py`` and ``SequenceDataset``
read)::

    data                      attrs: total (frames in all), env_args (JSON: env_name,
                              type, env_kwargs with the rate and the cell geometry)
    data/demo_0 ...           attrs: num_samples, model_file (the cell's MJCF),
                              lfd_studio_metadata (the demonstration's metadata, JSON)
        actions               (n, 3) commanded TCP target [m]
        obs/tcp_pose          (n, 7) x, y, z [m], qw, qx, qy, qz
        obs/wrench            (n, 6) fx, fy, fz [N], tx, ty, tz [N m], base frame
        obs/insertion_depth, obs/latch_engaged, obs/fixture_offset (n, 1),
        obs/jack_pose (n, 3)
        time                  (n,) the recorded sample times [s]
        rewards, dones        (n,) 1 at the last frame of a successful / every demo
    mask/train, mask/valid    demo names (bytes): the last tenth (at least one of two or
                              more) is ``valid``

All arrays are float64. ``states`` (MuJoCo's flattened physics state) is not
written: the studio records the TCP, the wrench and the task's measures, not
the joint state. Actions are metres in the base frame, inside [-1, 1] for the
cell's workspace, which ``get_dataset_info`` checks.

A file from elsewhere is read by its ``obs`` keys: the pose from
``obs/tcp_pose`` or robosuite's ``obs/robot0_eef_pos`` + ``obs/robot0_eef_quat``
(xyzw); the force from ``obs/wrench`` or ``obs/robot0_eef_force`` (+
``obs/robot0_eef_torque``); the time from ``time``, else from
``env_kwargs.control_freq`` in ``env_args``.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from app import limits
from app.services import demo_formats
from app.services.dataset_columns import (
    COLUMNS,
    columns_of,
    demonstration_of,
    metadata_json,
    read_metadata,
)
from sim import BUILTIN_TASKS, CellGeometry, Demonstration, InvalidDemonstration

__all__ = ["ENV_NAME", "cell_mjcf", "read_robomimic", "write_robomimic"]

ENV_NAME = "LfdStudioRJ45Insertion"
#: robomimic's EnvType for environments that are not robosuite's (gym-like).
_ENV_TYPE = 2


def cell_mjcf(geometry: CellGeometry | None = None) -> str:
    """``model_file``: an MJCF document naming the cell and carrying its geometry.

    It loads in MuJoCo as an empty world whose ``custom/text`` holds the cell's
    dimensions as JSON: ``sim``'s public API gives the compiled model, not its MJCF
    (the arm's meshes are read from the installed ``gymnasium-robotics`` at run time)."""
    data = json.dumps(asdict(geometry or CellGeometry()), separators=(",", ":"))
    quoted = data.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
    return (
        '<mujoco model="lfd-studio cell">\n'
        f'  <custom>\n    <text name="lfd_studio.cell_geometry" data="{quoted}"/>\n'
        "  </custom>\n</mujoco>\n"
    )


def _common_task(demos: Sequence[Demonstration]) -> str:
    """The assembly task the demonstrations were recorded on (those from before tasks:
    rj45); a mix is named as such."""
    names = {str(d.meta.get("task", "rj45")) for d in demos}
    return names.pop() if len(names) == 1 else "mixed:" + ",".join(sorted(names))


def write_robomimic(
    demos: Sequence[Demonstration], target: Path | io.BytesIO, *, valid_fraction: float = 0.1
) -> dict[str, Any]:
    """Write ``demos`` as ``data/demo_0``, ``data/demo_1``, ... into the HDF5 file
    ``target`` (a path, or an in-memory buffer). Returns ``{"episodes", "frames",
    "train", "valid"}``."""
    if not demos:
        raise InvalidDemonstration("there are no demonstrations to export")
    names = [f"demo_{i}" for i in range(len(demos))]
    n_valid = 0 if len(demos) < 2 else max(1, round(valid_fraction * len(demos)))
    task = _common_task(demos)
    geometry = BUILTIN_TASKS[task].geometry if task in BUILTIN_TASKS else None
    model = cell_mjcf(geometry)
    rates = sorted({float(d.rate) for d in demos})
    env_args = {
        "env_name": ENV_NAME,
        "type": _ENV_TYPE,
        "env_kwargs": {
            "rates_hz": rates,
            "control_freq": rates[0] if len(rates) == 1 else None,
            "task": task,
            "geometry": asdict(geometry) if geometry is not None else None,
            "units": {c.hdf5: c.unit for c in COLUMNS},
        },
    }
    with h5py.File(target, "w") as f:
        data = f.create_group("data")
        for name, demo in zip(names, demos, strict=True):
            g = data.create_group(name)
            n = demo.samples
            g.attrs["num_samples"] = n
            g.attrs["model_file"] = model
            g.attrs["lfd_studio_metadata"] = metadata_json(demo)
            for c, values in zip(COLUMNS, columns_of(demo).values(), strict=True):
                g.create_dataset(c.hdf5, data=values[:, 0] if c.hdf5 == "time" else values)
            last = np.zeros(n)
            last[-1] = 1.0
            g.create_dataset("dones", data=last.astype(np.int64))
            g.create_dataset("rewards", data=last * float(demo.success))
        data.attrs["total"] = int(sum(d.samples for d in demos))
        data.attrs["env_args"] = json.dumps(env_args)
        mask = f.create_group("mask")
        mask.create_dataset("train", data=np.array(names[: len(names) - n_valid], dtype="S"))
        mask.create_dataset("valid", data=np.array(names[len(names) - n_valid :], dtype="S"))
    return {
        "episodes": len(demos),
        "frames": int(sum(d.samples for d in demos)),
        "train": len(names) - n_valid,
        "valid": n_valid,
    }


def _open(source: Path | bytes) -> h5py.File:
    try:
        return h5py.File(io.BytesIO(source) if isinstance(source, bytes) else source, "r")
    except (OSError, ValueError) as exc:
        raise InvalidDemonstration(
            f"not a readable HDF5 file (truncated, corrupt or another format): {exc}"
        ) from exc


def read_robomimic(source: Path | bytes) -> list[Demonstration]:
    """Every ``data/demo_N`` of the robomimic file ``source`` (a path or its bytes), in
    the order of N."""
    with _open(source) as f:
        data = f.get("data")
        if not isinstance(data, h5py.Group):
            raise InvalidDemonstration(
                "the HDF5 file has no 'data' group; a robomimic file keeps its "
                "demonstrations as data/demo_0, data/demo_1, ..."
            )
        env = _env_args(data)
        groups = {
            str(k): g
            for k, g in data.items()
            if str(k).startswith("demo_") and str(k)[5:].isdigit() and isinstance(g, h5py.Group)
        }
        if not groups:
            raise InvalidDemonstration("the HDF5 file's 'data' group has no demo_N groups")
        demos = []
        for name in sorted(groups, key=lambda k: int(k[5:])):
            try:
                demos.append(_demo(groups[name], env))
            except InvalidDemonstration as exc:
                raise InvalidDemonstration(f"data/{name}: {exc}") from None
            except (OSError, ValueError, TypeError, KeyError) as exc:
                raise InvalidDemonstration(f"data/{name} does not read: {exc}") from exc
    return demos


def _env_args(data: h5py.Group) -> dict[str, Any]:
    raw = data.attrs.get("env_args")
    if raw is None:
        return {}
    try:
        env = json.loads(raw.decode() if isinstance(raw, bytes) else str(raw))
    except json.JSONDecodeError as exc:
        raise InvalidDemonstration(f"data's env_args attribute is not JSON: {exc}") from exc
    return env if isinstance(env, dict) else {}


def _array(g: h5py.Group, path: str, rows: int | None = None) -> np.ndarray | None:
    item = g.get(path)
    if not isinstance(item, h5py.Dataset):
        return None
    if item.shape and item.shape[0] > limits.MAX_SAMPLES:
        raise InvalidDemonstration(
            f"{path} has {item.shape[0]} samples; at most {limits.MAX_SAMPLES} are accepted"
        )
    arr = np.asarray(item[()], dtype=np.float64)
    arr = arr.reshape(arr.shape[0], -1) if arr.ndim >= 1 else arr
    if rows is not None and arr.shape[0] != rows:
        raise InvalidDemonstration(f"{path} has {arr.shape[0]} rows, the pose has {rows}")
    return arr


def _obs_keys(g: h5py.Group) -> list[str]:
    obs = g.get("obs")
    return sorted(str(k) for k in obs) if isinstance(obs, h5py.Group) else []


def _demo(g: h5py.Group, env: dict[str, Any]) -> Demonstration:
    pose = _array(g, "obs/tcp_pose")
    if pose is None:
        pos, quat = _array(g, "obs/robot0_eef_pos"), _array(g, "obs/robot0_eef_quat")
        if pos is None or quat is None:
            raise InvalidDemonstration(
                f"no TCP pose (obs keys: {_obs_keys(g)}); learning needs it: "
                "obs/tcp_pose (x, y, z, qw, qx, qy, qz) or obs/robot0_eef_pos + "
                "obs/robot0_eef_quat (xyzw) would serve"
            )
        pose = np.hstack([pos, quat[:, [3, 0, 1, 2]]])
    n = pose.shape[0]
    wrench = _array(g, "obs/wrench", n)
    if wrench is None:
        force, torque = _array(g, "obs/robot0_eef_force", n), _array(g, "obs/robot0_eef_torque", n)
        if force is None:
            raise InvalidDemonstration(
                f"no wrist force (obs keys: {_obs_keys(g)}); learning needs it: "
                "obs/wrench (fx, fy, fz, tx, ty, tz) or obs/robot0_eef_force would serve"
            )
        wrench = np.hstack([force, np.zeros((n, 3)) if torque is None else torque])
    cols = {"observation.state": pose, "observation.wrench": wrench}
    raw = g.attrs.get("lfd_studio_metadata")
    for c in COLUMNS[2:]:
        if c.key == "action" and raw is None:
            continue  # another tool's actions are its own commands (deltas, joints, gripper)
        if c.hdf5 != "time" and (arr := _array(g, c.hdf5, n)) is not None:
            cols[c.key] = arr
    t = _array(g, "time", n)
    meta = read_metadata(raw, "lfd_studio_metadata") if raw is not None else _foreign_meta(env)
    if t is None:
        freq = (env.get("env_kwargs") or {}).get("control_freq")
        if not isinstance(freq, int | float) or isinstance(freq, bool) or not freq > 0:
            raise InvalidDemonstration(
                "no time base: no 'time' dataset and no env_kwargs.control_freq in env_args; "
                "a (n,) 'time' dataset [s] or a control_freq [Hz] would serve"
            )
        t = np.arange(n) / float(freq)
        meta.setdefault("rate", float(freq))
    return demonstration_of(cols, t.reshape(-1), demo_formats.check_metadata(meta))


def _foreign_meta(env: dict[str, Any]) -> dict[str, Any]:
    return {
        "source": "import",
        "success": False,
        "meta": {"imported_from": "robomimic", "env_name": str(env.get("env_name", "?"))},
    }
