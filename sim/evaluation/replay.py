"""The evaluation on recorded traces, without MuJoCo: record a run's evaluator inputs,
keep a set of them in one file, replay the evaluator (and the safety stop) on them.

The evaluator reads nothing but its inputs: per control step the contact force and the
TCP's deviation from its reference (base frame), per evaluation tick the time, the
expected force and its standard deviation, and the latch's click (the reseat). A run
whose amplitude stop is disabled (its limit at the top of its range) records what the
evaluator would have seen up to the moment a run with the default limits stops, and
beyond, so a replay with any configuration shows when that configuration stops it.

A replay starts a fresh evaluator where its trace starts: a set keeps each run from
:data:`LEAD` s before the plug's first contact (before it the evaluator is quiet: the
force states are in the middle, the swing trackers wait for a contact and the contact
fit for wall forces). A set stores the control-rate samples as integer steps of
:data:`QUANTUM` (0.1 mN, 1 nm: below what the float32 of a millimetre holds) from one
sample to the next (the deviation's second differences), a column at a time, which
compress well; tick times as float64, tick inputs as float32.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.evaluation.config import EvaluationConfig
from sim.evaluation.evaluator import Assessment, ForceStateEvaluator
from sim.evaluation.stop import StopDecision, judged_amplitude, stop_decision

__all__ = [
    "LEAD",
    "Replay",
    "RunTrace",
    "TraceRecorder",
    "load_traces",
    "replay",
    "save_traces",
    "stop_in_time",
]

#: Seconds of each trace kept before the plug's first contact (longer than the contact
#: fit's ring of tick extremes, so a replay's ring holds the same samples as the run's).
LEAD = 1.5
_LATERAL = slice(0, 2)
#: (6,) the stored resolution of a step's force [N] and deviation [m].
QUANTUM = np.array([1e-4, 1e-4, 1e-4, 1e-9, 1e-9, 1e-9])


@dataclass
class RunTrace:
    """One run's evaluator inputs (base frame, SI units) and what the run made of them.

    Attributes:
        dt: control step [s]. axes: (3, 3) the evaluation's axes (columns, base frame).
        k0: the control step index of the first stored step (its time is ``k0 * dt``).
        steps: (n, 6) per control step the contact force [N] and the deviation [m].
        tick_t: (m,) tick times [s]. tick_steps: (m,) control steps in each tick.
        tick_in: (m, 9) per tick the expected force, its standard deviation [N] and the
            deviation [m]. reseat: (m,) the latch clicked at this tick.
        spring: (m,) a spring in the hole touched the part in this tick (a set recorded
            without it reads all False).
        judged: (m,) the largest amplitude the run's evaluator judged per tick [m].
        meta: the case (disturbance, seed, phase) and the run's times
            (``onset_s``, ``engaged_s``, ``latch_s``, ``end_s``).
    """

    dt: float
    axes: np.ndarray
    k0: int
    steps: np.ndarray
    tick_t: np.ndarray
    tick_steps: np.ndarray
    tick_in: np.ndarray
    reseat: np.ndarray
    judged: np.ndarray
    spring: np.ndarray | None = None
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.spring is None:
            self.spring = np.zeros(self.tick_t.shape[0], dtype=np.bool_)


@dataclass
class TraceRecorder:
    """Collects a run's evaluator inputs (:class:`~sim.execution.session.RunSession` calls
    :meth:`begin`, :meth:`step` every control step and :meth:`tick` every tick)."""

    dt: float = 0.001
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    k0: int = 0
    _steps: list[np.ndarray] = field(default_factory=list)
    _ticks: list[tuple[float, np.ndarray, bool, float, float, int, bool]] = field(
        default_factory=list
    )
    _n: int = 0

    def begin(self, dt: float, axes: np.ndarray) -> None:
        self.dt, self.axes = dt, np.array(axes, dtype=np.float64)
        self._steps, self._ticks, self._n = [], [], 0

    def step(self, k: int, force: np.ndarray, tcp: np.ndarray, x_ref: np.ndarray) -> None:
        if not self._steps:
            self.k0 = k
        self._steps.append(np.concatenate([force, tcp - x_ref]))
        self._n += 1

    def tick(
        self,
        t: float,
        f_exp: np.ndarray,
        f_sigma: np.ndarray,
        deviation: np.ndarray,
        a: Assessment,
        peak: float,
        *,
        reseat: bool,
        spring: bool = False,
    ) -> None:
        inputs = np.concatenate([f_exp, f_sigma, deviation])
        judged = float(judged_amplitude(a)[_LATERAL].max())
        self._ticks.append((t, inputs, reseat, judged, peak, self._n, spring))
        self._n = 0

    def finish(self, meta: dict[str, object], *, contact_force: float) -> RunTrace:
        """The trace from :data:`LEAD` s before the first tick whose largest |F| reached
        ``contact_force`` [N] (the whole run without one), with ``meta``."""
        ticks = self._ticks
        peaks = np.array([tk[4] for tk in ticks])
        touched = np.flatnonzero(peaks >= contact_force)
        first = 0
        if touched.size:
            t_first = ticks[int(touched[0])][0]
            first = int(np.searchsorted([tk[0] for tk in ticks], t_first - LEAD))
        n_steps = np.array([tk[5] for tk in ticks], dtype=np.int64)
        skip = int(n_steps[:first].sum())
        steps = np.array(self._steps[skip:], dtype=np.float32).reshape(-1, 6)
        kept = ticks[first:]
        return RunTrace(
            dt=self.dt,
            axes=self.axes,
            k0=self.k0 + skip,
            steps=steps,
            tick_t=np.array([tk[0] for tk in kept]),
            tick_steps=n_steps[first:].astype(np.int16),
            tick_in=np.array([tk[1] for tk in kept], dtype=np.float32).reshape(-1, 9),
            reseat=np.array([tk[2] for tk in kept], dtype=np.bool_),
            spring=np.array([tk[6] for tk in kept], dtype=np.bool_),
            judged=np.array([tk[3] for tk in kept], dtype=np.float32),
            meta=dict(meta),
        )


@dataclass(frozen=True, kw_only=True)
class Replay:
    """What a configuration makes of a trace: the first stop (None without one), its
    time [s], and the largest amplitude judged per tick [m] up to it (lateral axes)."""

    stop: StopDecision | None
    stop_s: float | None
    judged: np.ndarray


def replay(trace: RunTrace, config: EvaluationConfig, *, through: bool = False) -> Replay:
    """Run a fresh evaluator with ``config`` (resolved against the cell) over ``trace``,
    judging the safety stop every tick; it ends at the first stop unless ``through``."""
    ev = ForceStateEvaluator(config, trace.dt, axes=trace.axes)
    steps = trace.steps.astype(np.float64)
    inputs = trace.tick_in.astype(np.float64)
    springs = trace.spring
    assert springs is not None  # RunTrace fills it in
    zero = np.zeros(3)
    judged = np.zeros(trace.tick_t.shape[0])
    k, j = trace.k0, 0
    first: StopDecision | None = None
    stop_s = None
    for i in range(trace.tick_t.shape[0]):
        for _ in range(int(trace.tick_steps[i])):
            ev.step(steps[j, :3], steps[j, 3:], zero, k * trace.dt)
            k, j = k + 1, j + 1
        t = float(trace.tick_t[i])
        a = ev.assess(t, inputs[i, :3], inputs[i, 3:6], inputs[i, 6:], spring=bool(springs[i]))
        if trace.reseat[i]:
            ev.reseat(inputs[i, 6:])
        judged[i] = judged_amplitude(a)[_LATERAL].max()
        decision = stop_decision(ev.config, a, ev.take_tick_peak())
        if decision is not None and first is None:
            first, stop_s = decision, t
            if not through:
                return Replay(stop=first, stop_s=stop_s, judged=judged[: i + 1])
    return Replay(stop=first, stop_s=stop_s, judged=judged)


def stop_in_time(meta: dict[str, object], stop_s: float | None) -> bool:
    """Whether a stop at ``stop_s`` [s] (None: none) meets the band's requirement for the
    run ``meta`` describes: within one period of the vibration reaching the part (the
    later of the slide's start, ``onset_s``, and the engagement, ``engaged_s``) and
    before the latch (``latch_s``), or before the part engaged at all (with a phase lead
    the fixture's chamfer swings against the approaching part)."""
    if stop_s is None:
        return False
    engaged, latch = meta.get("engaged_s"), meta.get("latch_s")
    if engaged is None or float(engaged) > stop_s:  # type: ignore[arg-type]
        return True
    start = max(float(meta["onset_s"]), float(engaged))  # type: ignore[arg-type]
    in_period = stop_s - start <= 1.0 / float(meta["frequency_hz"])  # type: ignore[arg-type]
    return in_period and (latch is None or stop_s < float(latch))  # type: ignore[arg-type]


_ARRAYS = ("steps", "tick_t", "tick_steps", "tick_in", "reseat", "judged", "spring")


def _encode(steps: np.ndarray) -> np.ndarray:
    """(n, 6) samples as (6, n) int32 steps of :data:`QUANTUM`: the force's from the sample
    before, the deviation's (smooth) second differences; a column a row (each from zero)."""
    q = np.rint(steps.astype(np.float64) / QUANTUM).astype(np.int64).T
    d = np.diff(q, axis=1, prepend=0)
    d[3:] = np.diff(d[3:], axis=1, prepend=0)
    return d.astype(np.int32)


def _decode(steps: np.ndarray) -> np.ndarray:
    d = steps.astype(np.int64)
    d[3:] = np.cumsum(d[3:], axis=1)
    return (np.cumsum(d, axis=1).T * QUANTUM).astype(np.float32)


def save_traces(path: Path, traces: list[RunTrace]) -> None:
    """Write ``traces`` to one LZMA-compressed ``.npz`` (each array concatenated over the runs,
    with offsets; the runs' scalars and ``meta`` as JSON)."""
    out: dict[str, np.ndarray] = {}
    for name in _ARRAYS:
        parts = [getattr(tr, name) for tr in traces]
        out[f"{name}_offsets"] = np.cumsum([0] + [p.shape[0] for p in parts])
        if name == "steps":  # (6, n): a column a row
            out[name] = np.concatenate([_encode(p) for p in parts], axis=1)
        else:
            out[name] = np.concatenate(parts)
    out["axes"] = np.array([tr.axes for tr in traces])
    header = [{"dt": tr.dt, "k0": tr.k0, "meta": tr.meta} for tr in traces]
    out["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    # an .npz (np.load reads it) compressed with LZMA: half of what zlib leaves
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_LZMA) as zf:
        for name, array in out.items():
            with zf.open(f"{name}.npy", "w") as f:
                np.lib.format.write_array(f, array)


def load_traces(path: Path) -> list[RunTrace]:
    """The traces :func:`save_traces` wrote to ``path``."""
    with np.load(path) as z:
        header = json.loads(bytes(z["header"]).decode())
        arrays = {name: (z[name], z[f"{name}_offsets"]) for name in _ARRAYS if name in z}
        axes = z["axes"]
    traces = []
    for r, h in enumerate(header):
        parts = {n: a[off[r] : off[r + 1]] for n, (a, off) in arrays.items() if n != "steps"}
        steps, off = arrays["steps"]
        parts["steps"] = _decode(steps[:, off[r] : off[r + 1]])
        traces.append(RunTrace(dt=h["dt"], axes=axes[r], k0=h["k0"], meta=h["meta"], **parts))
    return traces
