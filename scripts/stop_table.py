"""Safety-stop timing across amplitude x frequency x vibration phase, as a JSON table.

Usage (from the repository root)::

    .venv/bin/python scripts/stop_table.py --amplitudes 1.0,1.2 --frequencies 0.2,3,5 \
        --trials 2 --seeds 0 > stop_table.json

    # the docs' table (docs/stop-table.md): references taught from demonstration seeds 0-13, 16
    # frequencies, the plain onset and 4 seeded phase leads, on 2 processes
    .venv/bin/python scripts/stop_table.py --amplitudes 1.0,1.4 --demo-seeds 0-13 \
        --frequencies 0.2,0.3,0.5,0.7,0.8,1,1.25,1.5,1.75,2,2.5,3,3.5,4,4.5,5 \
        --trials 4 --processes 2 --markdown docs/stop-table.md > stop_table.json

Each case is one headless run of the reference learned from the six scripted
demonstrations (``synthesize_many(6, seed=demo_seed)``) with the default execution
configuration and the vibration's phase at the planned engagement drawn as the
``vibration`` experiment draws it (:func:`sim.experiments.vibration.trial_phases`; phase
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
  (trust >= 1 estimate or the certain lower bound), the margin to the threshold (the
  band's middle: 1.2 mm for RJ45) for cases that must not stop.

The ``band`` summary counts, against the resolution band of the default
evaluation (``amplitude_limit`` and ``amplitude_limit + amplitude_band``), the
cases at or below the limit that stopped and those at or above the band's top
that did not stop in time, each listed. Progress (one line per case) goes to
stderr, the table to stdout; ``--markdown FILE`` also writes the summary as a page of
the docs (``docs/stop-table.md``), with the command and the date.

The evaluator never reads the fixture; the table reads the cell's clock only.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from datetime import date
from pathlib import Path
from typing import Any


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def run_case(executor, amplitude_mm: float, freq: float, phase: float | None) -> dict[str, object]:
    """One run; returns the case's row (see the module docstring)."""
    from sim import Disturbance
    from sim.evaluation.replay import stop_in_time
    from sim.evaluation.stop import judged_amplitude

    executor.config = replace(executor.config, onset_phase=phase)
    dist = Disturbance(kind="vibration", amplitude=amplitude_mm * 1e-3, frequency=freq)
    session = executor.start(dist)
    judged_max = 0.0
    while not session.tick():
        a = session.assessment
        if a is not None:  # along the jack's lateral axes, x and y
            judged_max = max(judged_max, float(judged_amplitude(a)[:2].max()))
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
        in_time = stop_in_time({**s, "frequency_hz": freq}, float(s["stop_s"]))  # type: ignore[arg-type]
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


def per_seed(fn: Callable[..., list], work: list[tuple], processes: int) -> list[list]:
    """``fn(*w)`` for each ``w`` of ``work`` (one demonstration seed's share each), on up to
    ``processes`` spawned worker processes."""
    if processes == 1 or len(work) == 1:
        return [fn(*w) for w in work]
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(min(processes, len(work))) as pool:
        return pool.starmap(fn, work)


def taught_executor(task_ref: str, demo_seed: int):
    """An executor of the reference learned from six scripted demonstrations of
    ``demo_seed`` in a cell of the task ``task_ref`` (a name or a TOML file)."""
    from learning import learn
    from sim import Cell, CellConfig, load_task
    from sim.control.reference import Reference
    from sim.execution.executor import Executor
    from sim.teaching.demonstrator import synthesize_many

    cell = Cell(CellConfig(task=load_task(task_ref)))
    reference = Reference.from_model(learn(synthesize_many(6, seed=demo_seed, cell=cell)))
    return Executor(cell, reference)


def seed_rows(
    task_ref: str,
    demo_seed: int,
    amplitudes: list[float],
    frequencies: list[float],
    phases: list[float | None],
) -> list[dict[str, object]]:
    """Every case for the reference taught from ``demo_seed`` (one worker's share)."""
    executor = taught_executor(task_ref, demo_seed)
    task = executor.cell.task.name
    rows = []
    for amp in amplitudes:
        for freq in frequencies:
            for ph in phases:
                row = {"task": task, "demo_seed": demo_seed, **run_case(executor, amp, freq, ph)}
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    return rows


def default_band_mm(clearance: float) -> tuple[float, float]:
    """The default evaluation's resolution band for a part with ``clearance`` [m] per
    side: (limit, limit + band) [mm]."""
    from sim.evaluation.config import EvaluationConfig

    cfg = EvaluationConfig().resolved(clearance)
    limit = cfg.amplitude_limit * 1e3
    return limit, round(limit + cfg.amplitude_band * 1e3, 6)  # type: ignore[operator]


def band_summary(rows: list[dict[str, object]], clearance: float) -> dict[str, object]:
    """Misses and false stops against the default resolution band of a part with
    ``clearance`` [m] per side (module docstring)."""
    limit, top = default_band_mm(clearance)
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


def summarize(
    rows: list[dict[str, object]], amplitudes: list[float], frequencies: list[float]
) -> dict[str, dict[str, object]]:
    """Per amplitude and frequency: cases stopped, stopped before the part engaged (the
    hole's chamfer swung against the approaching part), the latest stop after engagement
    in periods, whether every stop was in time (None where none stopped), the largest
    amplitude judged."""
    summary: dict[str, dict[str, object]] = {}
    for amp in amplitudes:
        for freq in frequencies:
            sel = [r for r in rows if r["amplitude_mm"] == amp and r["frequency_hz"] == freq]
            stopped = [r for r in sel if r["stop_periods"] is not None]
            engaged = [r["stop_periods"] for r in stopped if not r["before_engaged"]]
            summary[f"{amp:g}mm@{freq:g}Hz"] = {
                "stopped": f"{len(stopped)}/{len(sel)}",
                "before_engaged": sum(bool(r["before_engaged"]) for r in stopped),
                "worst_stop_periods": max(engaged) if engaged else None,  # type: ignore[type-var]
                "all_in_time": all(r["in_time"] for r in stopped) if stopped else None,
                "max_judged_mm": max(float(r["max_judged_mm"]) for r in sel),  # type: ignore[arg-type]
            }
    return summary


def _yes_no(value: object) -> str:
    return "-" if value is None else ("yes" if value else "no")


def markdown(
    table: dict[str, Any], command: str, n_seeds: int, n_phases: int, took: str = ""
) -> str:
    """The docs page of a table: the band's verdict, then a row per amplitude and
    frequency (cases stopped, the latest stop in periods, all in time, the largest
    amplitude judged), then the cases against the band."""
    band = table["band"]
    task = table.get("task", "rj45")
    lines = [
        f"# The safety stop's table: {task}",
        "",
        f"Generated by `{command}` on {date.today().isoformat()} (do not edit by hand"
        f"{'; ' + took if took else ''}).",
        "",
        f"References taught from {n_seeds} demonstration seed(s), {n_phases} onset phase(s) "
        "per case (the plain onset at engagement and seeded phase leads). The resolution "
        f"band is {band['limit_mm']:g}-{band['band_top_mm']:g} mm (the limit, and the limit "
        "plus the part's play across its opening).",
        "",
        f"- stopped at or below the limit: **{band['stopped_at_or_below_limit']}**",
        f"- late (not within one period, or after the latch) at or above the band's top: "
        f"**{band['late_at_or_above_top']}**",
        "",
        "A stop before engagement is in time (the hole's chamfer swung against the "
        "approaching part); the latest stop is counted from the moment the vibration "
        "reached the engaged part, in periods.",
        "",
        "| case | stopped | of them before engagement | latest stop [periods] "
        "| stops in time | largest judged [mm] |",
        "|---|---|---|---|---|---|",
    ]
    for case, row in table["summary"].items():
        worst = row["worst_stop_periods"]
        lines.append(
            f"| {case} | {row['stopped']} | {row['before_engaged']} | "
            f"{'-' if worst is None else worst} | "
            f"{_yes_no(row['all_in_time'])} | {row['max_judged_mm']:.3f} |"
        )
    for title, key in (("Stopped at or below the limit", "stopped_cases"), ("Late", "late_cases")):
        cases = band[key]
        lines += ["", f"## {title}", "", "none" if not cases else ""]
        lines += [
            f"- seed {c['demo_seed']}, {c['amplitude_mm']:g} mm at {c['frequency_hz']:g} Hz, "
            f"phase {c['phase_rad']}: stop at {c['stop_periods']} periods, "
            f"{c['max_judged_mm']} mm judged"
            for c in cases
        ]
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--task", default="rj45", help="a built-in task or a TOML file")
    p.add_argument(
        "--amplitudes",
        default=None,
        help="mm, comma separated (default: the limit, 1.0, "
        "and the band's top, 1.0 + 2 x the task's clearance)",
    )
    p.add_argument("--frequencies", default="0.2,0.25,0.5,1,2,3,4,5", help="Hz")
    p.add_argument("--trials", type=int, default=2, help="seeded phases per seed")
    p.add_argument("--seeds", default="0", help="phase seeds, comma separated")
    p.add_argument("--demo-seeds", default="0", help="demonstration seeds: 0,3 or 0-13 (inclusive)")
    p.add_argument("--demo-seed", type=int, default=None, help="one demonstration seed")
    p.add_argument("--processes", type=int, default=1, help="worker processes (one seed each)")
    p.add_argument("--no-plain", action="store_true", help="skip the phase-0 onset case")
    p.add_argument("--markdown", type=Path, default=None, help="also write the docs page")
    args = p.parse_args(argv)
    from sim import InvalidParameter, load_task

    try:
        task = load_task(args.task)
    except InvalidParameter as exc:
        p.error(str(exc))
    try:
        amplitudes = (
            _floats(args.amplitudes) if args.amplitudes else [*default_band_mm(task.clearance)]
        )
        frequencies = _floats(args.frequencies)
        demo_seeds = [args.demo_seed] if args.demo_seed is not None else _seeds(args.demo_seeds)
        phase_seeds = _seeds(args.seeds)
    except ValueError as exc:
        p.error(f"not a number list: {exc}")
    if not amplitudes or not frequencies or not demo_seeds:
        p.error("--amplitudes, --frequencies and --demo-seeds need at least one value")
    if args.processes < 1 or args.trials < 0:
        p.error("--processes must be >= 1 and --trials >= 0")

    from sim.experiments.vibration import trial_phases

    phases: list[float | None] = [] if args.no_plain else [None]
    for seed in phase_seeds:
        phases += trial_phases(args.trials, seed) if args.trials > 0 else []
    if not phases:
        p.error("no cases: --no-plain with --trials 0")
    work = [(args.task, seed, amplitudes, frequencies, phases) for seed in demo_seeds]
    t0 = time.monotonic()
    rows = [r for share in per_seed(seed_rows, work, args.processes) for r in share]
    summary = summarize(rows, amplitudes, frequencies)
    table = {"task": task.name, "rows": rows, "summary": summary}
    table["band"] = band_summary(rows, task.clearance)
    if args.markdown is not None:
        cmd = " ".join(["scripts/stop_table.py", *(argv if argv is not None else sys.argv[1:])])
        took = f"{len(rows):,} runs in {time.monotonic() - t0:.0f} s on {args.processes} processes"
        args.markdown.write_text(markdown(table, cmd, len(demo_seeds), len(phases), took))
    json.dump(table, sys.stdout, indent=1)
    print()
    return 0 if all(math.isfinite(float(r["max_judged_mm"])) for r in rows) else 1  # type: ignore[arg-type]


if __name__ == "__main__":
    raise SystemExit(main())
