"""``lfd-studio bench teach``: what recording costs and how long synthesis takes.

Figures (one JSON object):
    rtf_record_off: sim seconds per wall second of one scripted demonstration
        (seed 0, the demonstrator driving the haptic mapping), cell stepped bare.
    rtf_record_on: the same demonstration stepped through the recorder at 100 Hz.
    record_ratio: real-time factor with recording over without (goal >= 0.95), from
        the shortest process CPU time of each over ``reps`` alternating runs (other
        processes on a shared machine only ever add to it).
    record_ratio_wall: the same ratio from the shortest wall times.
    demo_sim_s: simulated length of that demonstration [s].
    synth_six_wall_s: wall time to synthesise six demonstrations, seeds 0-5,
        including building the cell (goal < 10 s).
    synth_all_success: all six succeeded.
    device_*: device input (gamepad, SpaceMouse, keyboard on the studio page in
        Chromium) to TCP target, in simulation ticks beyond the page's send interval
        (goal <= 2; :mod:`app.commands._bench_device`); ``--no-device`` skips them.

The real-time factors are from the best (least disturbed) of the ``reps`` runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from app.commands import _bench_device
from app.commands._report import print_figures
from sim import Cell
from sim.teaching.demonstrator import ScriptedDemonstrator, synthesize_many
from sim.teaching.haptic import HapticMapping
from sim.teaching.recorder import Recorder, RecorderConfig

#: Goals from the issue.
GOAL_RATIO = 0.95
GOAL_SYNTH_S = 10.0


def _run(cell: Cell, *, record: bool, seed: int = 0) -> tuple[float, float, float]:
    """(simulated, wall, CPU seconds) of one scripted demonstration."""
    cell.reset()
    haptic = HapticMapping(cell)
    demonstrator = ScriptedDemonstrator(haptic, seed=seed)
    recorder = Recorder(cell, RecorderConfig(rate=100.0), haptic=haptic)
    advance = recorder.advance if record else cell.advance
    t_sim = cell.data.time
    t0, c0 = time.perf_counter(), time.process_time()
    if record:
        recorder.start(source="scripted", seed=seed)
    for n in demonstrator.updates():
        advance(n)
    if record:
        recorder.stop()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return cell.data.time - t_sim, wall, cpu


def measure(reps: int = 9, device: bool = True) -> dict[str, object]:
    cell = Cell()
    _run(cell, record=True)  # warm-up: compiled kernels, caches
    wall = {True: np.inf, False: np.inf}
    cpu = {True: np.inf, False: np.inf}
    sim_s = 0.0
    for _ in range(reps):
        for record in (False, True):
            sim_s, w, c = _run(cell, record=record)
            wall[record], cpu[record] = min(wall[record], w), min(cpu[record], c)
    t0 = time.perf_counter()
    demos = synthesize_many(6, seed=0, rate=100.0)
    synth_s = time.perf_counter() - t0
    ratio = cpu[False] / cpu[True]
    devices = _bench_device.measure() if device else {}
    return {
        "rtf_record_off": round(sim_s / wall[False], 2),
        "rtf_record_on": round(sim_s / wall[True], 2),
        "record_ratio": round(ratio, 3),
        "record_ratio_wall": round(wall[False] / wall[True], 3),
        "record_ratio_goal": GOAL_RATIO,
        "demo_sim_s": round(sim_s, 3),
        "synth_six_wall_s": round(synth_s, 3),
        "synth_six_goal_s": GOAL_SYNTH_S,
        "synth_all_success": all(d.success for d in demos),
        "synth_durations_s": [round(d.duration, 2) for d in demos],
        "goals_met": bool(
            ratio >= GOAL_RATIO
            and synth_s < GOAL_SYNTH_S
            and devices.get("device_goals_met", True) is not False
        ),
        "rate_hz": 100.0,
        **devices,
    }


def main(args: argparse.Namespace) -> int:
    print_figures(measure(device=not args.no_device), as_json=args.json)
    return 0
