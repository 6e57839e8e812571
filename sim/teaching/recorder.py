"""Recording a demonstration from the cell as it is stepped, with streaming.

Step the cell through :meth:`Recorder.advance` (it calls :meth:`Cell.advance`
in runs of whole physics steps and samples in between). Sample ``i`` is taken
at the physics step nearest ``i / rate`` after :meth:`Recorder.start`; when
the rate divides the physics rate (1 kHz: 50, 100, 125, 200, 250, 500, 1000
Hz...) the samples are exactly uniform, otherwise each lies within half a
physics step of the ideal time and its ``t`` is the true simulation time, so
the mean rate is exact either way.

The hot path copies raw quantities (site poses, the cell's low-pass filtered
F/T reading from :meth:`Cell.force_sources`, joint positions) into a
preallocated row with a compiled kernel; turning them into the
:class:`~sim.teaching.demonstration.Demonstration` fields (compensated base-frame
wrench, quaternion, depth, latch) is vectorised and done per chunk, with the
same code as the cell: :meth:`Cell.wrench_of` and :meth:`Cell.insertion_of` (the
tests check the recorded last sample against :meth:`Cell.state`). The
demonstration carries the jack's pose at :meth:`Recorder.start` and the TCP's
pose at the first sample (its frames).

Streaming: ``on_chunk(arrays)`` receives every ``chunk_seconds`` the newly
recorded samples as a dict of the :data:`~sim.teaching.demonstration.ARRAY_FIELDS`
arrays (``t``: (k,), ``position``: (k, 3), ...), and the rest on
:meth:`Recorder.stop`; the chunks concatenate to the final demonstration. If
the callback raises, the error propagates, and the samples are kept and sent
again with the next chunk.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from sim.cell.core import Cell
from sim.cell.kinematics import mat_to_quat
from sim.errors import InvalidParameter, RecorderError
from sim.teaching.demonstration import ARRAY_FIELDS, Demonstration

if TYPE_CHECKING:
    from sim.teaching.haptic import HapticMapping

#: Allowed recording rates [Hz] (also at most the physics rate).
RATE_RANGE = (50.0, 1000.0)
ChunkCallback = Callable[[dict[str, np.ndarray]], object]
# Raw row layout: time, tcp pos (3), tcp xmat (9), filtered F/T force and torque in the
# sensor frame (3 + 3), sensor xmat (9), sensor pos (3), plug subtree CoM (3), target (3),
# fixture slide position, latch angle.
_RAW = 39


@njit(cache=True, nogil=True)
def _gather(  # noqa: PLR0917 (a compiled kernel takes positional arrays)
    row: np.ndarray,
    time: float,
    xpos: np.ndarray,
    xmat: np.ndarray,
    sens: np.ndarray,
    com: np.ndarray,
    qpos: np.ndarray,
    target: np.ndarray,
    idx: np.ndarray,
) -> None:
    """Copy one raw sample (layout above) from the MjData arrays into ``row`` (39,).

    ``idx``: tcp site, sensor site, plug body, force and torque offsets in ``sens``
    (the wrist reading), fixture and latch qpos addresses.
    """
    tcp, ft, plug, fs, ts, fq, lq = idx[0], idx[1], idx[2], idx[3], idx[4], idx[5], idx[6]
    row[0] = time
    for j in range(3):
        row[1 + j] = xpos[tcp, j]
        row[13 + j] = sens[fs + j]
        row[16 + j] = sens[ts + j]
        row[28 + j] = xpos[ft, j]
        row[31 + j] = com[plug, j]
        row[34 + j] = target[j]
    for j in range(9):
        row[4 + j] = xmat[tcp, j]
        row[19 + j] = xmat[ft, j]
    row[37] = qpos[fq]
    row[38] = qpos[lq]


def check_rate(rate: object, timestep: float = 0.001) -> float:
    """``rate`` [Hz] as a float within :data:`RATE_RANGE` and at most ``1 / timestep``."""
    try:
        r = float(rate)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidParameter(f"recording rate must be a number of Hz, got {rate!r}") from None
    lo, hi = RATE_RANGE[0], min(RATE_RANGE[1], 1.0 / timestep)
    if not (np.isfinite(r) and lo <= r <= hi * (1 + 1e-9)):
        raise InvalidParameter(f"recording rate must be within [{lo:g}, {hi:g}] Hz, got {rate!r}")
    return r


@dataclass(frozen=True, kw_only=True)
class RecorderConfig:
    """Recording parameters.

    Attributes:
        rate: samples per second [Hz], within :data:`RATE_RANGE`.
        chunk_seconds: how often ``on_chunk`` is called [s], within [0.01, 60].
        capacity_seconds: initial buffer length [s] (it grows as needed).
    """

    rate: float = 100.0
    chunk_seconds: float = 0.5
    capacity_seconds: float = 30.0

    def __post_init__(self) -> None:
        check_rate(self.rate)
        if not (np.isfinite(self.chunk_seconds) and 0.01 <= self.chunk_seconds <= 60.0):
            raise InvalidParameter(
                f"chunk_seconds must be within [0.01, 60] s, got {self.chunk_seconds}"
            )
        if not (np.isfinite(self.capacity_seconds) and 1.0 <= self.capacity_seconds <= 3600.0):
            raise InvalidParameter(
                f"capacity_seconds must be within [1, 3600] s, got {self.capacity_seconds}"
            )


class Recorder:
    """Records one demonstration at a time from ``cell``.

    Args:
        cell: the cell to sample; step it through :meth:`advance` while recording.
        config: rate and chunking.
        on_chunk: optional streaming callback, see the module docstring.
        haptic: the haptic mapping whose scale is stored with the demonstration.
    """

    def __init__(
        self,
        cell: Cell,
        config: RecorderConfig | None = None,
        *,
        on_chunk: ChunkCallback | None = None,
        haptic: HapticMapping | None = None,
    ) -> None:
        self.cell = cell
        self.config = config or RecorderConfig()
        self.on_chunk = on_chunk
        self.haptic = haptic
        m, d = cell.model, cell.data
        self._data = d
        self._dt = float(m.opt.timestep)
        self._tcp, self._ft = m.site("tcp").id, m.site("ft_site").id
        self._plug = m.body("plug").id
        # The cell's live low-pass filtered wrist reading (6,): force, torque in the sensor
        # frame; what Cell.wrench rotates and compensates for the plug's weight (3,) [N].
        self._sens = cell.force_sources()[0]
        self._fs, self._ts = 0, 3
        self._fq = int(m.jnt_qposadr[m.joint("fixture_slide").id])
        # a task without a latch: any address (insertion_of reads no angle for it)
        self._lq = int(m.jnt_qposadr[m.joint("latch").id]) if cell.geometry.latch else self._fq
        self._idx = np.array(
            [self._tcp, self._ft, self._plug, self._fs, self._ts, self._fq, self._lq],
            dtype=np.int64,
        )
        # Views into MjData (stable for the data's lifetime), read in the hot path.
        self._xpos, self._xmat = d.site_xpos, d.site_xmat
        self._com, self._qpos = d.subtree_com, d.qpos
        self._recording = False
        self._count = 0
        self._raw = np.empty((0, _RAW))
        self._out: dict[str, np.ndarray] = {}
        self._meta: dict[str, Any] = {}

    # -- state --------------------------------------------------------------

    @property
    def recording(self) -> bool:
        return self._recording

    @property
    def samples(self) -> int:
        """Samples recorded so far in the current (or last) recording."""
        return self._count

    @property
    def rate(self) -> float:
        """Rate of the current (or next) recording [Hz]."""
        return self._rate if self._recording else float(self.config.rate)

    # -- commands -----------------------------------------------------------

    def start(
        self,
        *,
        rate: float | None = None,
        source: str = "gizmo",
        seed: int | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        """Start recording now (the first sample is taken immediately, ``t = 0``).

        Raises:
            RecorderError: already recording (the running recording goes on).
            InvalidParameter: ``rate`` out of range (nothing starts).
        """
        if self._recording:
            raise RecorderError("already recording: stop() the current demonstration first")
        r = check_rate(self.config.rate if rate is None else rate, self._dt)
        self._rate = r
        self._sps = 1.0 / (r * self._dt)  # physics steps per sample
        cap = int(self.config.capacity_seconds * r) + 2
        self._raw = np.empty((cap, _RAW))
        self._out = {k: np.empty((cap, *shape)) for k, shape in ARRAY_FIELDS.items()}
        self._count = self._converted = self._emitted = 0
        self._t0 = float(self._data.time)
        self._inv_dt = 1.0 / self._dt
        self._next_k = self._last_k = 0
        self._chunk_n = max(1, round(self.config.chunk_seconds * r))
        meta = {"task": self.cell.task.name, **(meta or {})}
        self._meta = {"source": source, "seed": seed, "meta": meta}
        self._pose = self.cell.fixture_pose  # the jack's pose it is taught at
        self._quat_prev: np.ndarray | None = None
        self._recording = True
        self._sample(0)

    def advance(self, n: int = 1) -> None:
        """Step the cell ``n`` physics steps, sampling on schedule while recording.

        Raises:
            RecorderError: the cell was reset (its clock went back) during the recording.
        """
        if not self._recording:
            self.cell.advance(n)
            return
        cell_advance = self.cell.advance
        k = round((self._data.time - self._t0) * self._inv_dt)  # physics steps since start
        if k < self._last_k:
            raise RecorderError(
                "the cell's clock went back while recording (was it reset?); stop() keeps "
                "the samples recorded until then"
            )
        while True:
            due = self._next_k - k
            if due > n:
                cell_advance(n)
                return
            if due > 0:
                cell_advance(due)
                n -= due
                k += due
            self._sample(k)

    def partial(self) -> Demonstration:
        """What has been recorded so far, marked incomplete; recording goes on."""
        if not self._recording:
            raise RecorderError("not recording: start() a demonstration first")
        return self._demonstration(complete=False)

    def stop(self) -> Demonstration:
        """Stop and return the demonstration (kept even if the task did not finish).

        ``success`` comes from the cell's state now; ``complete`` is False when
        the task did not finish (stopped before success).

        Raises:
            RecorderError: not recording, or fewer than 2 samples (the recorder
                is then idle again and may start anew).
        """
        if not self._recording:
            raise RecorderError("not recording: start() a demonstration before stop()")
        if self._count < 2:
            self._recording = False
            raise RecorderError(
                f"only {self._count} sample recorded; a demonstration needs at least 2, i.e. "
                f"at least {1.0 / self._rate:g} s of recording at {self._rate:g} Hz"
            )
        if self.on_chunk is not None and self._emitted < self._count:
            self._emit()  # if the callback raises, we are still recording: stop() again
        success = self.cell.insertion()[3]
        demo = self._demonstration(complete=success)
        self._recording = False
        return demo

    # -- internals ----------------------------------------------------------

    def _sample(self, k_now: int) -> None:
        i = self._count
        if i == self._raw.shape[0]:
            self._grow()
        _gather(
            self._raw[i],
            self._data.time,
            self._xpos,
            self._xmat,
            self._sens,
            self._com,
            self._qpos,
            self.cell.target,
            self._idx,
        )
        self._count, self._last_k = i + 1, k_now
        # Next sample: the next ideal time after now (skips any that were missed when
        # the cell was stepped behind the recorder's back).
        nxt = max(i + 1, int(k_now / self._sps) + 1)
        self._next_k = round(nxt * self._sps)
        if self.on_chunk is not None and self._count - self._emitted >= self._chunk_n:
            self._emit()

    def _grow(self) -> None:
        self._raw = np.concatenate([self._raw, np.empty_like(self._raw)])
        self._out = {k: np.concatenate([v, np.empty_like(v)]) for k, v in self._out.items()}

    def _emit(self) -> None:
        assert self.on_chunk is not None
        self._convert()
        a, b = self._emitted, self._count
        self.on_chunk({k: v[a:b].copy() for k, v in self._out.items()})
        self._emitted = b

    def _convert(self) -> None:
        """Fill the output arrays for the raw rows not converted yet (vectorised)."""
        a, b = self._converted, self._count
        if a == b:
            return
        raw, out = self._raw[a:b], self._out
        out["t"][a:b] = raw[:, 0] - self._t0
        tip = raw[:, 1:4]
        out["position"][a:b] = tip
        out["orientation"][a:b] = self._quats(raw[:, 4:13])
        r_ft = raw[:, 19:28].reshape(-1, 3, 3)
        out["force"][a:b], out["torque"][a:b] = self.cell.wrench_of(
            r_ft, raw[:, 13:16], raw[:, 16:19], raw[:, 31:34] - raw[:, 28:31]
        )
        out["handle"][a:b] = raw[:, 34:37]
        fix = raw[:, 37]
        out["fixture"][a:b] = fix
        depth, latch, _ = self.cell.insertion_of(tip, fix, raw[:, 38])
        out["depth"][a:b] = depth
        out["latch"][a:b] = latch
        self._converted = b

    def _quats(self, xmats: np.ndarray) -> np.ndarray:
        """(k, 9) row-major rotations -> (k, 4) wxyz quaternions, sign-continuous in time."""
        q = np.array([mat_to_quat(r) for r in xmats]).reshape(-1, 4)
        prev = np.concatenate([q[:1] if self._quat_prev is None else self._quat_prev[None], q[:-1]])
        flips = np.cumprod(np.where(np.sum(q * prev, axis=1) < 0.0, -1.0, 1.0))
        q *= flips[:, None]
        self._quat_prev = q[-1].copy()
        return q

    def _demonstration(self, *, complete: bool) -> Demonstration:
        self._convert()
        n = self._count
        if n < 2:
            raise RecorderError(f"only {n} sample recorded so far; a demonstration needs 2")
        meta = {**self._meta["meta"], "timestep": self._dt, "start_time": self._t0}
        return Demonstration(
            **{k: v[:n].copy() for k, v in self._out.items()},
            rate=self._rate,
            scale=self.haptic.scale if self.haptic is not None else 1.0,
            success=bool(self.cell.insertion()[3]),
            complete=complete,
            source=self._meta["source"],
            seed=self._meta["seed"],
            meta=meta,
            fixture_pose=self._pose,
            start_position=self._out["position"][0].copy(),
            start_orientation=self._out["orientation"][0].copy(),
        )
