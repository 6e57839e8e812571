"""Safety-stop timing across amplitude x frequency x vibration phase, as a JSON table.

Usage (from the repository root)::

    .venv/bin/python scripts/stop_table.py --amplitudes 1.0,1.2 --frequencies 0.2,3,5 \
        --trials 2 --seeds 0 > stop_table.json

    # the README's table: references taught from demonstration seeds 0-13, 16
    # frequencies, the plain onset and 4 seeded phase leads, on 2 processes
    .venv/bin/python scripts/stop_table.py --amplitudes 1.0,1.2 --demo-seeds 0-13 \
        --frequencies 0.2,0.3,0.5,0.7,0.8,1,1.25,1.5,1.75,2,2.5,3,3.5,4,4.5,5 \
        --trials 4 --processes 2 > stop_table.json

Each case is one headless run of the reference learned from the six scripted
demonstrations (``synthesize_many(6, seed=demo_seed)``) with the default execution
configuration and the vibration's phase at the planned engagement drawn as the
``vibration`` experiment draws it (:func:`sim.experiments.trial_phases`; phase
``null`` is the plain onset at engagement, phase 0). Per case it reports:

- ``stop_periods``: stop time after the vibration reaches the plug (the later of
  the slide's start and the engagement) in periods of the vibration, None without
  a stop; ``stop_periods_from_slide``: the same from the slide's start (with a phase
  lead the slide starts before the plug is in the jack);
- ``latch_periods``: when the latch engaged, same origin; ``in_time``: the stop came
  within one period or before the latch, whichever is first, or before the plug
  engaged at all (``before_engaged``: with a phase lead the jack's chamfer already
  swings against the approaching plug); None without a stop;
- ``max_judged_mm``: the largest amplitude the stop judged on the fixture's axis
  (trust >= 1 estimate or the certain lower bound), the margin to the 1.1 mm
  threshold for cases that must not stop.

The ``band`` summary counts, against the resolution band of the default
evaluation (``amplitude_limit`` and ``amplitude_limit + amplitude_margin``), the
cases at or below the limit that stopped and those at or above the band's top
that did not stop in time, each listed. Progress (one line per case) goes to
stderr, the table to stdout.

The evaluator never reads the fixture; the table reads the cell's clock only.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace

import numpy as np


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def run_case(executor, amplitude_mm: float, freq: float, phase: float | None) -> dict[str, object]:
    """One run; returns the case's row (see the module docstring)."""
    from sim import Disturbance

    executor.config = replace(executor.config, onset_phase=phase)
    dist = Disturbance(kind="vibration", amplitude=amplitude_mm * 1e-3, frequency=freq)
    session = executor.start(dist)
    lateral = np.asarray(session.evaluator.lateral)
    judged_max = 0.0
    while not session.tick():
        a = session.assessment
        if a is None:
            continue
        judged = np.maximum(np.where(a.trust >= 1, a.amplitude, 0.0), a.amplitude_floor)
        judged_max = max(judged_max, float(judged[lateral].max()))
    res = session.result()
    s = res.summary
    period = 1.0 / freq
    onset = s["onset_s"]
    engaged = s["engaged_s"]
    start = None if onset is None else max(float(onset), float(engaged or onset))

    def periods(t: object, origin: float | None) -> float | None:
        if t is None or origin is None:
            return None
        return round((float(t) - origin) / period, 3)  # type: ignore[arg-type]

    stop_p = periods(s["stop_s"], start)
    latch_p = periods(s["latch_s"], start)
    before_engaged = s["stop_s"] is not None and engaged is None
    in_time = None
    if stop_p is not None:
        in_time = before_engaged or bool(stop_p <= 1.0 and (latch_p is None or stop_p < latch_p))
    return {
        "amplitude_mm": amplitude_mm,
        "frequency_hz": freq,
        "phase_rad": None if phase is None else round(phase, 4),
        "outcome": res.outcome,
        "stop_periods": stop_p,
        "stop_periods_from_slide": periods(s["stop_s"], None if onset is None else float(onset)),
        "latch_periods": latch_p,
        "in_time": in_time,
        "before_engaged": before_engaged,
        "stop_too_late": bool(s["stop_too_late"]),
        "max_judged_mm": round(judged_max * 1e3, 4),
    }


def _seeds(text: str) -> list[int]:
    """``0,3,5`` or ``0-13`` (inclusive), or a mix: ``0-2,7``."""
    out: list[int] = []
    for part in (v.strip() for v in text.split(",") if v.strip()):
        lo, sep, hi = part.partition("-")
        out += list(range(int(lo), int(hi) + 1)) if sep else [int(lo)]
    return out


def seed_rows(
    demo_seed: int, amplitudes: list[float], frequencies: list[float], phases: list[float | None]
) -> list[dict[str, object]]:
    """Every case for the reference taught from ``demo_seed`` (one worker's share)."""
    from learning import learn
    from sim import Cell
    from sim.demonstrator import synthesize_many
    from sim.execution import Executor
    from sim.reference import Reference

    reference = Reference.from_model(learn(synthesize_many(6, seed=demo_seed)))
    executor = Executor(Cell(), reference)
    rows = []
    for amp in amplitudes:
        for freq in frequencies:
            for ph in phases:
                row = {"demo_seed": demo_seed, **run_case(executor, amp, freq, ph)}
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    return rows


def band_summary(rows: list[dict[str, object]]) -> dict[str, object]:
    """Misses and false stops against the default resolution band (module docstring)."""
    from sim.evaluation_config import EvaluationConfig

    cfg = EvaluationConfig()
    limit = cfg.amplitude_limit * 1e3
    top = limit + cfg.amplitude_margin * 1e3
    low = [r for r in rows if float(r["amplitude_mm"]) <= limit + 1e-9]  # type: ignore[arg-type]
    high = [r for r in rows if float(r["amplitude_mm"]) >= top - 1e-9]  # type: ignore[arg-type]
    stopped = [r for r in low if r["stop_periods"] is not None]
    late = [r for r in high if not r["in_time"]]
    return {
        "limit_mm": limit,
        "band_top_mm": round(top, 6),
        "stopped_at_or_below_limit": f"{len(stopped)}/{len(low)}",
        "late_at_or_above_top": f"{len(late)}/{len(high)}",
        "stopped_cases": stopped,
        "late_cases": late,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--amplitudes", default="1.0,1.2,1.5,2,5", help="mm, comma separated")
    p.add_argument("--frequencies", default="0.2,0.25,0.5,1,2,3,4,5", help="Hz")
    p.add_argument("--trials", type=int, default=2, help="seeded phases per seed")
    p.add_argument("--seeds", default="0", help="phase seeds, comma separated")
    p.add_argument("--demo-seeds", default="0", help="demonstration seeds: 0,3 or 0-13 (inclusive)")
    p.add_argument("--demo-seed", type=int, default=None, help="one demonstration seed")
    p.add_argument("--processes", type=int, default=1, help="worker processes (one seed each)")
    p.add_argument("--no-plain", action="store_true", help="skip the phase-0 onset case")
    args = p.parse_args(argv)
    try:
        amplitudes, frequencies = _floats(args.amplitudes), _floats(args.frequencies)
        demo_seeds = [args.demo_seed] if args.demo_seed is not None else _seeds(args.demo_seeds)
        phase_seeds = _seeds(args.seeds)
    except ValueError as exc:
        p.error(f"not a number list: {exc}")
    if not amplitudes or not frequencies or not demo_seeds:
        p.error("--amplitudes, --frequencies and --demo-seeds need at least one value")
    if args.processes < 1 or args.trials < 0:
        p.error("--processes must be >= 1 and --trials >= 0")

    from sim.experiments import trial_phases

    phases: list[float | None] = [] if args.no_plain else [None]
    for seed in phase_seeds:
        phases += trial_phases(args.trials, seed) if args.trials > 0 else []
    if not phases:
        p.error("no cases: --no-plain with --trials 0")
    work = [(seed, amplitudes, frequencies, phases) for seed in demo_seeds]
    if args.processes == 1 or len(demo_seeds) == 1:
        shares = [seed_rows(*w) for w in work]
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(min(args.processes, len(work))) as pool:
            shares = pool.starmap(seed_rows, work)
    rows = [r for share in shares for r in share]
    summary: dict[str, dict[str, object]] = {}
    for amp in amplitudes:
        for freq in frequencies:
            sel = [r for r in rows if r["amplitude_mm"] == amp and r["frequency_hz"] == freq]
            stops = [r["stop_periods"] for r in sel if r["stop_periods"] is not None]
            summary[f"{amp:g}mm@{freq:g}Hz"] = {
                "stopped": f"{len(stops)}/{len(sel)}",
                "worst_stop_periods": max(stops) if stops else None,  # type: ignore[type-var]
                "all_in_time": all(r["in_time"] for r in sel),
                "max_judged_mm": max(float(r["max_judged_mm"]) for r in sel),  # type: ignore[arg-type]
            }
    table = {"rows": rows, "summary": summary, "band": band_summary(rows)}
    json.dump(table, sys.stdout, indent=1)
    print()
    return 0 if all(math.isfinite(float(r["max_judged_mm"])) for r in rows) else 1  # type: ignore[arg-type]


if __name__ == "__main__":
    raise SystemExit(main())
