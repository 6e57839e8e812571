"""What a demonstration becomes in the ecosystem's dataset formats: one table of columns.

LeRobot (:mod:`app.services.lerobot_format`) and robomimic
(:mod:`app.services.robomimic_format`) both write the columns of
:data:`COLUMNS`, named per sample, in SI units and the base frame:

==========================  =====================  ============================================
LeRobot key                 robomimic dataset      per sample
==========================  =====================  ============================================
``observation.state``       ``obs/tcp_pose``       TCP pose: x, y, z [m], qw, qx, qy, qz (wxyz)
``observation.wrench``      ``obs/wrench``         fx, fy, fz [N], tx, ty, tz [N m] on the plug
``action``                  ``actions``            the commanded TCP target x, y, z [m]
``studio.insertion_depth``  ``obs/insertion_depth``  depth of the plug in the jack [m]
``studio.latch_engaged``    ``obs/latch_engaged``  1.0 once the latch has snapped, else 0.0
``studio.fixture_offset``   ``obs/fixture_offset`` fixture slide along the jack's y axis [m]
``studio.jack_pose``        ``obs/jack_pose``      the jack's pose offset x, y [m], yaw [rad]
``studio.time``             ``time``               the recorded sample time [s], float64
==========================  =====================  ============================================

Every column is float64, so that export then import gives back the very
numbers that were recorded and a model learned from them is the same model.
The action is the position target the haptic input produced (the handle's
mapped position); the studio records no orientation command.

:func:`resample` puts a demonstration on a grid of ``fps`` frames per second
(linear for the continuous channels, normalised linear for the quaternion,
the last sample held for the latch flag, which is 0 or 1).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim import Demonstration, InvalidDemonstration

__all__ = [
    "BY_KEY",
    "COLUMNS",
    "Column",
    "columns_of",
    "demonstration_of",
    "metadata_json",
    "on_grid",
    "read_metadata",
    "resample",
    "task_text",
]


@dataclass(frozen=True, kw_only=True)
class Column:
    """One named per-sample column of the exchange formats.

    Attributes:
        key: its LeRobot feature key.
        hdf5: its path below ``data/demo_N`` in a robomimic file.
        names: one name per element.
        unit: units of the elements, for ``info.json`` and the docs.
        needed: learning cannot go on without it (an import refuses a file without it).
    """

    key: str
    hdf5: str
    names: tuple[str, ...]
    unit: str
    needed: bool = False

    @property
    def width(self) -> int:
        return len(self.names)


COLUMNS: tuple[Column, ...] = (
    Column(
        key="observation.state",
        hdf5="obs/tcp_pose",
        names=("x", "y", "z", "qw", "qx", "qy", "qz"),
        unit="m, m, m, quaternion wxyz; TCP in the base frame",
        needed=True,
    ),
    Column(
        key="observation.wrench",
        hdf5="obs/wrench",
        names=("fx", "fy", "fz", "tx", "ty", "tz"),
        unit="N, N, N, N m, N m, N m; environment on the plug, base frame",
        needed=True,
    ),
    Column(
        key="action",
        hdf5="actions",
        names=("target_x", "target_y", "target_z"),
        unit="m; commanded TCP target from the haptic input, base frame",
    ),
    Column(
        key="studio.insertion_depth",
        hdf5="obs/insertion_depth",
        names=("depth",),
        unit="m",
    ),
    Column(key="studio.latch_engaged", hdf5="obs/latch_engaged", names=("latch",), unit="0 or 1"),
    Column(
        key="studio.fixture_offset",
        hdf5="obs/fixture_offset",
        names=("slide_y",),
        unit="m; along the jack's y axis",
    ),
    Column(
        key="studio.jack_pose",
        hdf5="obs/jack_pose",
        names=("x", "y", "yaw"),
        unit="m, m, rad; offset from the default jack pose",
    ),
    Column(key="studio.time", hdf5="time", names=("t",), unit="s; as recorded"),
)
BY_KEY = {c.key: c for c in COLUMNS}


def columns_of(demo: Demonstration) -> dict[str, np.ndarray]:
    """``{key: (n, width) float64}`` for every column of :data:`COLUMNS`."""
    n = demo.samples
    pose = np.array([demo.fixture_pose.x, demo.fixture_pose.y, demo.fixture_pose.yaw])
    return {
        "observation.state": np.hstack([demo.position, demo.orientation]),
        "observation.wrench": np.hstack([demo.force, demo.torque]),
        "action": np.array(demo.handle),
        "studio.insertion_depth": demo.depth.reshape(n, 1),
        "studio.latch_engaged": demo.latch.reshape(n, 1),
        "studio.fixture_offset": demo.fixture.reshape(n, 1),
        "studio.jack_pose": np.tile(pose, (n, 1)),
        "studio.time": demo.t.reshape(n, 1),
    }


def demonstration_of(
    cols: dict[str, np.ndarray], t: np.ndarray, metadata: dict[str, Any]
) -> Demonstration:
    """The demonstration of ``cols`` (as :func:`columns_of` gives them; only the
    :attr:`Column.needed` ones must be there) on the time base ``t`` (n,) [s].

    Missing optional columns read as: action = the TCP position, depth, latch and
    fixture offset 0, the jack at its default pose (unless ``metadata`` says where)."""
    for c in COLUMNS:
        if c.needed and c.key not in cols:
            raise InvalidDemonstration(f"no {c.key} column ({', '.join(c.names)})")
    n = int(t.shape[0])
    zero = np.zeros(n)
    state, wrench = cols["observation.state"], cols["observation.wrench"]
    meta = dict(metadata)
    if "studio.jack_pose" in cols and "fixture_pose" not in meta and n:
        x, y, yaw = (float(v) for v in cols["studio.jack_pose"][0])
        meta["fixture_pose"] = {"x": x, "y": y, "yaw": yaw}
    if "rate" not in meta:
        dt = float(np.median(np.diff(t))) if n > 1 else 0.0
        meta["rate"] = 1.0 / dt if dt > 0 else 0.0
    arrays = {
        "t": t,
        "position": state[:, :3],
        "orientation": state[:, 3:7],
        "force": wrench[:, :3],
        "torque": wrench[:, 3:6],
        "handle": cols.get("action", state[:, :3]),
        "fixture": cols["studio.fixture_offset"][:, 0] if "studio.fixture_offset" in cols else zero,
        "depth": cols["studio.insertion_depth"][:, 0] if "studio.insertion_depth" in cols else zero,
        "latch": cols["studio.latch_engaged"][:, 0] if "studio.latch_engaged" in cols else zero,
    }
    return Demonstration.from_arrays(arrays, meta)


def task_text(demo: Demonstration) -> str:
    """The episode's task in words (LeRobot's ``task``): the assembly task's name and goal."""
    name = str(demo.meta.get("task", "rj45"))
    return f"{name}: insert the plug into its jack until the latch engages"


def on_grid(demo: Demonstration, fps: float) -> bool:
    """True when ``demo`` is already sampled at ``fps`` (every step ``1 / fps`` within 1e-6 s)."""
    if not (math.isfinite(fps) and fps > 0):
        return False
    return bool(np.all(np.abs(np.diff(demo.t) - 1.0 / fps) < 1e-6))


def resample(demo: Demonstration, fps: float) -> Demonstration:
    """``demo`` on the grid ``t[0] + k / fps`` (k = 0, 1, ...; up to its last sample);
    itself when it is on that grid already (:func:`on_grid`).

    Continuous channels are interpolated linearly (the recording is band-limited
    well below both rates), the quaternion too and then normalised (successive
    samples are sign-continuous, so the chord stays near the arc), and the latch
    flag holds its last sample so it stays 0 or 1. The result's ``rate`` is ``fps``
    and its ``meta["resampled_from_hz"]`` the recorded rate."""
    if on_grid(demo, fps):
        return demo
    n = int(math.floor(demo.duration * fps + 1e-9)) + 1
    if n < 2:
        raise InvalidDemonstration(
            f"a {demo.duration:.3f} s demonstration has fewer than 2 frames at {fps:g} fps"
        )
    t = demo.t[0] + np.arange(n) / fps

    def lin(a: np.ndarray) -> np.ndarray:
        a2 = a.reshape(demo.samples, -1)
        out = np.column_stack([np.interp(t, demo.t, a2[:, j]) for j in range(a2.shape[1])])
        return out.reshape(n, *a.shape[1:])

    quat = lin(demo.orientation)
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    held = np.clip(np.searchsorted(demo.t, t, side="right") - 1, 0, demo.samples - 1)
    arrays = {
        "t": t,
        "position": lin(demo.position),
        "orientation": quat,
        "force": lin(demo.force),
        "torque": lin(demo.torque),
        "handle": lin(demo.handle),
        "fixture": lin(demo.fixture),
        "depth": lin(demo.depth),
        "latch": demo.latch[held],
    }
    meta = demo.metadata()
    meta["rate"] = float(fps)
    meta["meta"] = {**demo.meta, "resampled_from_hz": float(demo.rate)}
    return Demonstration.from_arrays(arrays, meta)


def metadata_json(demo: Demonstration) -> str:
    """``demo``'s metadata as one JSON line (what both formats keep per episode)."""
    return json.dumps(demo.metadata(), separators=(",", ":"))


def read_metadata(text: object, where: str) -> dict[str, Any]:
    """The metadata a file kept for a demonstration (:func:`metadata_json`), checked to
    be a JSON object; ``where`` names the place in the file for the error."""
    if isinstance(text, bytes):
        text = text.decode("utf-8", errors="replace")
    try:
        meta = json.loads(str(text))
    except json.JSONDecodeError as exc:
        raise InvalidDemonstration(f"{where} is not JSON: {exc}") from exc
    if not isinstance(meta, dict):
        raise InvalidDemonstration(f"{where} must be a JSON object")
    return meta
