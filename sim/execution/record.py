"""The record of a run: traces at the record rate plus events, as plain arrays."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.evaluation.evaluator import CLASS_NAMES

#: Trace names and their per-sample shapes.
TRACE_FIELDS: dict[str, tuple[int, ...]] = {
    "t": (),  # [s]
    "reference": (3,),  # reference position [m]
    "command": (3,),  # position commanded to the impedance loop [m]
    "position": (3,),  # actual TCP position [m]
    "force": (3,),  # measured force on the plug [N]
    "expected_force": (3,),  # [N]
    "state": (3,),  # S per axis (-1, 0, 1)
    "changes": (3,),  # H per axis
    "axis_class": (3,),  # 0 none, 1 translation, 2 vibration
    "classification": (),  # overall class index
    "rc": (3,),  # admittance weight per axis
    "amplitude": (3,),  # vibration amplitude estimate [m]
    "frequency": (3,),  # vibration frequency estimate [Hz]
    "trust": (3,),  # how much of the swing the estimates have seen (0, 1, 2)
    "fixture": (),  # fixture offset along Y [m]
    "depth": (),  # [m]
    "latch": (),  # 0 / 1
}


@dataclass(frozen=True, kw_only=True)
class RunRecord:
    """Traces (``TRACE_FIELDS``, each (n, ...)) and events (dicts with t, kind, reason)."""

    traces: dict[str, np.ndarray]
    events: list[dict[str, Any]]
    rate: float

    def __getattr__(self, name: str) -> np.ndarray:
        traces = self.__dict__.get("traces", {})
        if name in traces:
            return traces[name]
        raise AttributeError(name)

    def to_json(self, stride: int = 1) -> dict[str, Any]:
        out: dict[str, Any] = {k: v[::stride].tolist() for k, v in self.traces.items()}
        out["classification_names"] = list(CLASS_NAMES)
        out["events"] = self.events
        out["rate"] = self.rate / stride
        return out


class RunRecorder:
    """Collects samples every ``1/rate`` s of sim time (the executor ticks at 100 Hz)."""

    def __init__(self, *, rate: float, dt: float) -> None:
        self.rate = rate
        self._period = 1.0 / rate
        self._next = 0.0
        self._rows: dict[str, list[Any]] = {k: [] for k in TRACE_FIELDS}
        self.events: list[dict[str, Any]] = []
        self.last_class = "none"
        self._dt = dt

    def event(self, t: float, kind: str, reason: str, **data: Any) -> None:
        self.events.append({"t": round(float(t), 4), "kind": kind, "reason": reason, **data})

    def _due(self, t: float) -> bool:
        if t + 0.5 * self._dt < self._next:
            return False
        self._next += self._period
        return True

    def sample(
        self,
        s: Any,
        x_ref: np.ndarray,
        f_exp: np.ndarray,
        a: Any,
        rc: np.ndarray,
        command: np.ndarray,
    ) -> None:
        if not self._due(s.time):
            return
        self._append(
            s,
            x_ref,
            f_exp,
            rc,
            command,
            a.state,
            a.changes,
            a.axis_class,
            int(a.axis_class.max()),
            a.amplitude,
            a.frequency,
            a.trust,
        )

    def sample_plain(
        self, s: Any, x_ref: np.ndarray, f_exp: np.ndarray, rc: np.ndarray, command: np.ndarray
    ) -> None:
        """A sample while stopping (no evaluation): states and classes are zero."""
        if not self._due(s.time):
            return
        z = np.zeros(3)
        self._append(s, x_ref, f_exp, rc, command, z, z, z, 0, z, z, z)

    def _append(
        self,
        s,
        x_ref,
        f_exp,
        rc,
        command,
        state,
        changes,
        axis_class,
        cls,
        amp,
        freq,
        trust,
    ) -> None:
        r = self._rows
        r["t"].append(s.time)
        r["reference"].append(np.array(x_ref))
        r["command"].append(np.array(command))
        r["position"].append(s.tcp_position)
        r["force"].append(s.force)
        r["expected_force"].append(np.array(f_exp))
        r["state"].append(np.array(state, dtype=np.float64))
        r["changes"].append(np.array(changes, dtype=np.float64))
        r["axis_class"].append(np.array(axis_class, dtype=np.float64))
        r["classification"].append(float(cls))
        r["rc"].append(np.array(rc))
        r["amplitude"].append(np.array(amp))
        r["frequency"].append(np.array(freq))
        r["trust"].append(np.array(trust, dtype=np.float64))
        r["fixture"].append(s.fixture_offset)
        r["depth"].append(s.depth)
        r["latch"].append(1.0 if s.latch else 0.0)

    def finish(self) -> RunRecord:
        traces = {}
        for k, shape in TRACE_FIELDS.items():
            rows = self._rows[k]
            traces[k] = np.array(rows, dtype=np.float64) if rows else np.zeros((0, *shape))
        return RunRecord(traces=traces, events=self.events, rate=self.rate)
