"""A recorded demonstration: plain arrays plus metadata, no MuJoCo inside.

`learning/` consumes these values directly (they carry ``t``, ``position`` and
``force``), the store keeps them as ``.npy`` blobs, and ``demo synth`` writes
them as ``.npz`` files with :meth:`Demonstration.save`.

Every demonstration knows its frames: the jack's pose it was taught at
(``fixture_pose``, default the default pose, so that files from before it
existed read as taught there) and its start pose (the TCP's position and
orientation at the first sample unless given); :meth:`Demonstration.frames`
gives both as rotation + origin for the task-parameterised model. They travel
in :meth:`Demonstration.metadata` (``fixture_pose``: ``{"x", "y", "yaw"}`` [m,
m, rad], ``start_position``: 3 numbers [m], ``start_orientation``: 4 numbers
wxyz) and :meth:`Demonstration.from_arrays` reads them back.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from sim.cell.fixture import FixturePose, Frame, jack_frame
from sim.cell.scene import CellGeometry
from sim.errors import InvalidDemonstration, InvalidParameter

#: Array fields, in file order, with their per-sample shape.
ARRAY_FIELDS: dict[str, tuple[int, ...]] = {
    "t": (),  # sample time since the start of the recording [s]
    "position": (3,),  # TCP position in the base frame [m]
    "orientation": (4,),  # TCP orientation in the base frame, quaternion wxyz
    "force": (3,),  # force the environment exerts on the plug, base frame [N]
    "torque": (3,),  # torque the environment exerts on the plug, base frame [N m]
    "handle": (3,),  # haptic-mapped TCP target (what the operator commanded) [m]
    "fixture": (),  # fixture slide offset along the jack's y axis (base Y at yaw 0) [m]
    "depth": (),  # insertion depth of the plug in the jack [m]
    "latch": (),  # 1.0 when the latch tab has snapped behind the lip, else 0.0
}


@dataclass(frozen=True, kw_only=True)
class Demonstration:
    """One demonstration sampled at ``rate`` Hz.

    Attributes:
        t: (n,) sample times [s], strictly increasing, starting near 0.
        position: (n, 3) TCP position, base frame [m].
        orientation: (n, 4) TCP orientation quaternion (wxyz), base frame.
        force: (n, 3) compensated wrist force on the plug, base frame [N].
        torque: (n, 3) compensated wrist torque, base frame [N m].
        handle: (n, 3) TCP target produced by the haptic mapping [m].
        fixture: (n,) fixture slide offset along the jack's y axis [m].
        depth: (n,) insertion depth [m] (0 at the jack's mouth, positive inside).
        latch: (n,) latch engaged flag (0.0 / 1.0).
        rate: recording rate [Hz].
        scale: haptic scale in force at the end of the recording.
        success: full depth with the latch engaged at the end.
        complete: False when the recording was interrupted (stop before the task
            finished, or a crash); such demonstrations are kept, not dropped.
        source: who made it ("scripted", "gizmo", "rest", "import").
        seed: the scripted demonstrator's seed, or None.
        meta: free-form extra metadata (JSON-serialisable).
        fixture_pose: the jack's pose it was taught at (offsets from the default pose
            [m, m, rad]); a mapping ``{"x", "y", "yaw"}`` or 3 numbers are accepted.
        start_position: (3,) TCP position at the start, base frame [m]; not given (empty
            or None): ``position[0]``.
        start_orientation: (4,) TCP orientation at the start, wxyz; not given (empty or
            None): ``orientation[0]``.
    """

    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    handle: np.ndarray
    fixture: np.ndarray
    depth: np.ndarray
    latch: np.ndarray
    rate: float
    scale: float = 1.0
    success: bool = False
    complete: bool = True
    source: str = "scripted"
    seed: int | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    fixture_pose: FixturePose = field(default_factory=FixturePose)
    start_position: np.ndarray = field(default_factory=lambda: np.empty(0))
    start_orientation: np.ndarray = field(default_factory=lambda: np.empty(0))

    def __post_init__(self) -> None:
        n = None
        for name, tail in ARRAY_FIELDS.items():
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape[1:] != tail or arr.ndim != 1 + len(tail):
                raise InvalidDemonstration(
                    f"{name} must have shape (n{''.join(f', {d}' for d in tail)}), got {arr.shape}"
                )
            if n is None:
                n = arr.shape[0]
            elif arr.shape[0] != n:
                raise InvalidDemonstration(
                    f"{name} has {arr.shape[0]} samples but t has {n}; "
                    "all arrays need the same length"
                )
            if not np.all(np.isfinite(arr)):
                raise InvalidDemonstration(f"{name} contains NaN or inf samples")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        assert n is not None
        if n < 2:
            raise InvalidDemonstration(f"a demonstration needs at least 2 samples, got {n}")
        if np.any(np.diff(self.t) <= 0):
            raise InvalidDemonstration("t must be strictly increasing")
        if not (self.rate > 0 and np.isfinite(self.rate)):
            raise InvalidDemonstration(f"rate must be a positive number of Hz, got {self.rate}")
        self._check_frames()

    def _check_frames(self) -> None:
        try:
            object.__setattr__(self, "fixture_pose", FixturePose.coerce(self.fixture_pose))
        except InvalidParameter as exc:
            raise InvalidDemonstration(f"fixture_pose: {exc}") from None
        for name, first, size in (
            ("start_position", self.position[0], 3),
            ("start_orientation", self.orientation[0], 4),
        ):
            value = getattr(self, name)
            missing = value is None or (isinstance(value, np.ndarray) and value.size == 0)
            try:
                arr = np.array(first if missing else value, dtype=np.float64)
            except (TypeError, ValueError):
                arr = np.empty(0)
            if arr.shape != (size,) or not np.all(np.isfinite(arr)):
                raise InvalidDemonstration(
                    f"{name} must be {size} finite numbers, got {value!r:.80}"
                )
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # -- frames -------------------------------------------------------------

    def jack_frame(self, geometry: CellGeometry | None = None) -> Frame:
        """The jack frame it was taught in (``R_base_jack`` (3, 3), mouth centre (3,) [m])
        for the cell ``geometry`` (default: the default cell's)."""
        return jack_frame(self.fixture_pose, geometry)

    def start_frame(self) -> Frame:
        """The TCP's pose at the start: rotation (3, 3) ``R_base_tcp`` and position (3,) [m]."""
        rot = np.empty(9)
        q = np.asarray(self.start_orientation, dtype=np.float64)
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise InvalidDemonstration("start_orientation is a zero quaternion: no start frame")
        mujoco.mju_quat2Mat(rot, q / norm)
        return Frame(rotation=rot.reshape(3, 3), origin=np.array(self.start_position))

    def frames(self, geometry: CellGeometry | None = None) -> dict[str, Frame]:
        """``{"start": start_frame(), "jack": jack_frame(geometry)}``."""
        return {"start": self.start_frame(), "jack": self.jack_frame(geometry)}

    @property
    def samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Recording duration [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def peak_force(self) -> float:
        """Largest wrist force magnitude [N]."""
        return float(np.max(np.linalg.norm(self.force, axis=1)))

    def metadata(self) -> dict[str, Any]:
        """JSON-serialisable metadata, including summary figures."""
        return {
            "rate": float(self.rate),
            "scale": float(self.scale),
            "success": bool(self.success),
            "complete": bool(self.complete),
            "source": self.source,
            "seed": self.seed,
            "samples": self.samples,
            "duration_s": self.duration,
            "peak_force_n": self.peak_force,
            "meta": self.meta,
            "fixture_pose": self.fixture_pose.as_dict(),
            "start_position": np.asarray(self.start_position).tolist(),
            "start_orientation": np.asarray(self.start_orientation).tolist(),
        }

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in ARRAY_FIELDS}

    # -- files --------------------------------------------------------------

    def to_npz_bytes(self) -> bytes:
        buf = io.BytesIO()
        payload: dict[str, np.ndarray] = {
            **self.arrays(),
            "metadata": np.array(json.dumps(self.metadata())),
        }
        np.savez(buf, **payload)  # pyright: ignore[reportArgumentType]
        return buf.getvalue()

    def save(self, path: str | Path) -> None:
        """Write the demonstration as an ``.npz`` (arrays plus a JSON ``metadata`` entry)."""
        Path(path).write_bytes(self.to_npz_bytes())

    @classmethod
    def from_arrays(cls, arrays: dict[str, Any], metadata: dict[str, Any]) -> Demonstration:
        missing = [k for k in ARRAY_FIELDS if k not in arrays]
        if missing:
            raise InvalidDemonstration(
                f"missing arrays {missing}; a demonstration needs {list(ARRAY_FIELDS)}"
            )
        known = {f.name for f in fields(cls)} - set(ARRAY_FIELDS)
        kwargs = {k: v for k, v in metadata.items() if k in known}
        if "rate" not in kwargs:
            raise InvalidDemonstration("metadata must give the recording rate [Hz]")
        return cls(**{k: np.asarray(arrays[k], dtype=np.float64) for k in ARRAY_FIELDS}, **kwargs)

    @classmethod
    def from_npz_bytes(cls, data: bytes) -> Demonstration:
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files if k != "metadata"}
                metadata = json.loads(str(z["metadata"])) if "metadata" in z.files else {}
        except InvalidDemonstration:
            raise
        except Exception as exc:  # zipfile.BadZipFile, ValueError, KeyError, EOFError...
            raise InvalidDemonstration(f"not a readable demonstration .npz file: {exc}") from exc
        return cls.from_arrays(arrays, metadata)

    @classmethod
    def load(cls, path: str | Path) -> Demonstration:
        return cls.from_npz_bytes(Path(path).read_bytes())
