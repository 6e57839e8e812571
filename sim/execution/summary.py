"""The summary of a finished run: outcome, forces over the insertion, estimates, events."""

from __future__ import annotations

import numpy as np

from sim.cell.disturbance import Disturbance
from sim.evaluation.evaluator import CLASS_NAMES
from sim.evaluation.stop import StopDecision
from sim.execution.record import RunRecord

#: Index of the base axis along which the fixture vibrates (Table 1's FY). The one
#: place that names it: when the jack turns, this becomes a projection on its axis.
FIXTURE_AXIS = 1


def estimates(rec: RunRecord, sel: np.ndarray) -> dict[str, float]:
    """Vibration estimates over the ticks classified as vibration after engagement:
    median frequency, median and largest amplitude estimate (a stop may also act on the
    certain lower bound, ``Assessment.amplitude_floor``; its event names the amplitude)."""
    vib = sel & (rec.classification == 2) & (rec.amplitude.max(axis=1) > 0)
    if not np.any(vib):
        return {"amplitude_estimate_m": 0.0, "amplitude_max_m": 0.0, "frequency_estimate_hz": 0.0}
    amp = rec.amplitude[vib].max(axis=1)
    freq = rec.frequency[vib].max(axis=1)
    return {
        "amplitude_estimate_m": float(np.median(amp)),
        "amplitude_max_m": float(amp.max()),
        "frequency_estimate_hz": float(np.median(freq[freq > 0])) if np.any(freq > 0) else 0.0,
    }


def force_figures(rec: RunRecord, start: float | None, end: float | None) -> dict[str, object]:
    """Table 1's figures over the vibration window ``[start, end]`` [s] (the whole
    record where None): the mean force (3,) and, along the fixture axis, mean |F|,
    signed mean F and the 95th percentile |F| [N]."""
    t = rec.t
    sel = (t >= (start if start is not None else t[0])) & (t <= (end if end is not None else t[-1]))
    win = rec.force[sel] if np.any(sel) else rec.force[-1:]
    f = win[:, FIXTURE_AXIS]
    a = np.abs(f)
    return {
        "avg_f": win.mean(axis=0).tolist(),
        "avg_abs_fy": float(a.mean()),
        "avg_fy": float(f.mean()),
        "p95_abs_fy": float(np.percentile(a, 95)),
    }


def summarize(
    rec: RunRecord,
    *,
    outcome: str,
    controller: str,
    disturbance: Disturbance,
    times: dict[str, float | None],
    peak_force: float,
    peak_force_insertion: float,
    stop_decision: StopDecision | None = None,
) -> dict[str, object]:
    """The run's summary (a JSON-ready dict).

    ``times`` holds ``onset``, ``engaged``, ``stop``, ``latch`` (first time the latch was
    engaged) and ``end`` of the insertion [s], each None when it did not happen. The
    vibration window runs from the later of onset and engagement to the latch (or the
    record's end). ``stop_decision``, where the evaluation stopped the run: its kind
    (``stop_kind``: force or amplitude) and the amplitude it judged
    (``stop_amplitude_m``), which ``amplitude_max_m`` includes (a stop may come on the
    certain lower bound before any estimate is trusted).
    """
    f = rec.force
    engaged = times["engaged"]
    sel = rec.t >= (engaged if engaged is not None else rec.t[-1])
    fin = f[sel] if np.any(sel) else f[-1:]
    cls = rec.classification[sel] if np.any(sel) else rec.classification[-1:]
    worst = int(cls.max()) if cls.size else 0
    onset, latch, stop = times["onset"], times["latch"], times["stop"]
    window_start = max(onset, engaged) if onset is not None and engaged is not None else None
    window_end = latch if latch is not None else stop
    figures = estimates(rec, sel)
    if stop_decision is not None:
        figures["amplitude_max_m"] = max(figures["amplitude_max_m"], stop_decision.amplitude)
    return {
        "outcome": outcome,
        "success": outcome == "success",
        "stopped": outcome == "stopped",
        "controller": controller,
        "disturbance": {
            "kind": disturbance.kind,
            "amplitude_m": disturbance.amplitude,
            "frequency_hz": disturbance.frequency,
            "shift_m": disturbance.shift,
        },
        "onset_s": onset,
        "engaged_s": engaged,
        "stop_s": stop,
        "latch_s": latch,
        "stop_too_late": stop is not None and latch is not None and latch <= stop,
        "peak_force_n": peak_force,
        "peak_force_insertion_n": peak_force_insertion,
        "peak_force_recorded_n": float(np.linalg.norm(f, axis=1).max()),
        "avg_force_n": fin.mean(axis=0).tolist(),
        "avg_abs_force_n": np.abs(fin).mean(axis=0).tolist(),
        "vibration_window": force_figures(rec, window_start, window_end)
        if window_start is not None
        else None,
        "classification": CLASS_NAMES[worst],
        **figures,
        "stop_kind": stop_decision.kind if stop_decision is not None else None,
        "stop_amplitude_m": stop_decision.amplitude if stop_decision is not None else None,
        "final_depth_m": float(rec.depth[-1]),
        "latch": bool(rec.latch[-1] > 0.5),
        "duration_s": float(rec.t[-1] - rec.t[0]),
        "events": rec.events,
    }
