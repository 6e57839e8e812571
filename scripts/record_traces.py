"""Record the evaluator's inputs of a stop table's runs, for replay without MuJoCo.

Usage (from the repository root)::

    # the suite's set (tests/data/stop_traces.npz)
    .venv/bin/python scripts/record_traces.py --out tests/data/stop_traces.npz

Each case runs as ``scripts/stop_table.py`` runs it (the reference learned from six
scripted demonstrations of ``--demo-seeds``, the vibration's phase at engagement as the
``vibration`` experiment draws it), with the amplitude stop disabled (its limit at the
top of its range; the force limit stays), so that a replay sees what the evaluator sees
up to the moment a run with any other limits would stop
(:mod:`sim.evaluation.replay`). A run at or above the band's top is kept up to a period
and a half after the vibration reached the plug (a stop later than one period is late
either way), one at or below the limit to its end. Progress goes to stderr, one line a
case; the set's size and row count to stdout as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from stop_table import (  # scripts/ is on the path when run as a script
    _floats,
    _seeds,
    default_band_mm,
    per_seed,
    taught_executor,
)

DEFAULT_FREQS = "0.2,0.3,0.5,0.7,0.8,1,1.25,1.5,1.75,2,2.5,3,3.5,4,4.5,5"


def _kept_until(trace, meta: dict[str, object]) -> None:
    """Cut a trace that must stop (``meta["must_stop"]``) 1.5 periods after the vibration
    reached the plug (in place)."""
    if not meta["must_stop"] or meta["engaged_s"] is None:
        return
    start = max(float(meta["onset_s"]), float(meta["engaged_s"]))  # type: ignore[arg-type]
    end = start + 1.5 / float(meta["frequency_hz"])  # type: ignore[arg-type]
    n = int(np.searchsorted(trace.tick_t, end, side="right"))
    trace.steps = trace.steps[: int(trace.tick_steps[:n].astype(np.int64).sum())]
    for name in ("tick_t", "tick_steps", "tick_in", "reseat", "judged", "spring"):
        setattr(trace, name, getattr(trace, name)[:n])


def seed_traces(task_ref: str, demo_seed: int, amplitudes, frequencies, phases) -> list:
    """Every case's trace for the reference taught from ``demo_seed`` in a cell of the
    task ``task_ref``; a case at or above the band's top (the limit plus the task's
    play) must stop."""
    from sim import Disturbance
    from sim.evaluation.config import EvaluationConfig
    from sim.evaluation.replay import TraceRecorder

    executor = taught_executor(task_ref, demo_seed)
    task = executor.cell.task
    must_stop_mm = default_band_mm(task.clearance)[1]
    # the amplitude stop off: its limit at the top of the range the runs accept
    off = EvaluationConfig.with_limits(amplitude_limit_mm=5.0)
    traces = []
    for amp in amplitudes:
        for freq in frequencies:
            for ph in phases:
                executor.config = replace(executor.config, onset_phase=ph, evaluation=off)
                dist = Disturbance(kind="vibration", amplitude=amp * 1e-3, frequency=freq)
                recorder = TraceRecorder()
                res = executor.start(dist, trace=recorder)
                while not res.tick():
                    pass
                s = res.result().summary
                meta = {
                    "task": task.name,
                    "demo_seed": demo_seed,
                    "amplitude_mm": amp,
                    "frequency_hz": freq,
                    "phase_rad": ph,
                    "must_stop": amp >= must_stop_mm - 1e-9,
                    "outcome": s["outcome"],
                    **{k: s[k] for k in ("onset_s", "engaged_s", "latch_s", "stop_s")},
                }
                trace = recorder.finish(meta, contact_force=off.contact_force)
                _kept_until(trace, meta)
                traces.append(trace)
                print(json.dumps({**meta, "ticks": int(trace.tick_t.shape[0])}), file=sys.stderr)
    return traces


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument(
        "--amplitudes", default=None, help="mm (default: 1.0 and the band's top, per task)"
    )
    p.add_argument("--frequencies", default=DEFAULT_FREQS, help="Hz")
    p.add_argument("--demo-seeds", default="0,9", help="demonstration seeds: 0,9 or 0-13")
    p.add_argument("--trials", type=int, default=1, help="seeded phase leads per seed")
    p.add_argument("--seeds", default="0", help="phase seeds")
    p.add_argument("--no-plain", action="store_true", help="skip the plain onset")
    p.add_argument("--task", action="append", help="a task (repeat for more; default rj45)")
    p.add_argument("--processes", type=int, default=1)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    try:
        amplitudes = None if args.amplitudes is None else _floats(args.amplitudes)
        frequencies = _floats(args.frequencies)
        demo_seeds, phase_seeds = _seeds(args.demo_seeds), _seeds(args.seeds)
    except ValueError as exc:
        p.error(f"not a number list: {exc}")
    from sim.evaluation.replay import save_traces
    from sim.experiments.vibration import trial_phases

    phases: list[float | None] = [] if args.no_plain else [None]
    for seed in phase_seeds:
        phases += trial_phases(args.trials, seed) if args.trials > 0 else []
    from sim import InvalidParameter, load_task

    work = []
    for ref in args.task or ["rj45"]:
        try:
            task = load_task(ref)
        except InvalidParameter as exc:
            p.error(str(exc))
        amps = amplitudes or [*default_band_mm(task.clearance)]
        work += [(ref, s, amps, frequencies, phases) for s in demo_seeds]
    traces = [t for share in per_seed(seed_traces, work, args.processes) for t in share]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_traces(args.out, traces)
    print(json.dumps({"rows": len(traces), "bytes": args.out.stat().st_size}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
