"""``lfd-studio bench execute``: what admittance execution costs per control step.

Figures (one JSON object):
    admittance_us: the per-step outer loop (wrist force, admittance law,
        evaluation window, deviation extremes for the swing tracker) [us], timed
        by calling it as the control loop does, in contact.
    evaluation_us_per_step: the force-state evaluation at 100 Hz (states, classes,
        swing tracker, wall-contact fit, amplitude and frequency), amortised over
        the 10 control steps of each tick [us], on a 3 Hz swing with every sample in
        wall contact (the fit's worst case).
    overhead_us: their sum (goal <= 10 us).
    run_rtf: sim seconds per wall second of a whole run (1 mm 1 Hz vibration).
    experiment_vibration_s: wall time of the vibration experiment (3 frequencies
        x 2 controllers), learning from six scripted demonstrations included.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from app.commands._report import print_figures
from sim import Cell, Disturbance, straight_insertion
from sim.control.reference import Reference
from sim.evaluation.evaluator import ForceStateEvaluator
from sim.execution.executor import Executor
from sim.experiments.vibration import vibration_experiment


def _best(fn, reps: int = 5) -> float:
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure() -> dict[str, float]:
    from learning import learn
    from sim.teaching.demonstrator import synthesize_many

    t0 = time.perf_counter()
    model = learn(synthesize_many(6, seed=0))
    learn_s = time.perf_counter() - t0
    reference = Reference.from_model(model)
    cell = Cell()
    straight_insertion(cell)  # plug pressed at full depth: contact costs included
    session = Executor(cell, reference).start(Disturbance())
    straight_insertion(cell)
    n = 20_000
    hook = session._control  # the per-step outer loop of a run  # noqa: SLF001
    bare = _best(lambda: cell.advance(n // 4)) / (n // 4)

    def calls() -> None:
        session.k[0] = 0
        for _ in range(n):
            hook()

    adm_us = _best(calls) / n * 1e6  # the hook alone, called as the control loop calls it
    st = cell.state()
    zero = np.zeros(3)
    ticks = 2000
    # A 1 mm, 3 Hz swing along y at the control rate, the plug on one wall and then the
    # other for each half period (17 ticks): every sample feeds the wall-contact fit,
    # its worst case. Only the once-per-tick assessment is timed here; the per-step fold
    # is part of the outer loop above.
    per_tick = session.ticks
    walls = [np.array([0.0, side, 1.0]) for side in (-1.0, 1.0)]
    steps = np.arange(ticks * per_tick) * (0.01 / per_tick)
    devs = [np.array([0.0, 1e-3 * np.sin(2 * np.pi * 3.0 * t), 0.0]) for t in steps]

    def ticks_once() -> float:
        ev = ForceStateEvaluator(session.evaluator.config, session.dt)
        spent = 0.0
        for k in range(ticks):
            ev.push(walls[(k // 17) % 2])
            for i in range(per_tick):
                j = k * per_tick + i
                ev.fold(devs[j], zero, st.time + float(steps[j]))
            t_tick = st.time + (k + 1) * 0.01
            t0 = time.perf_counter()
            ev.assess(t_tick, zero, zero, devs[(k + 1) * per_tick - 1])
            spent += time.perf_counter() - t0
        return spent

    t_eval = min(ticks_once() for _ in range(5))
    eval_us = t_eval / ticks / per_tick * 1e6
    t0 = time.perf_counter()
    res = Executor(Cell(), reference).run(
        Disturbance(kind="vibration", amplitude=0.001, frequency=1.0)
    )
    run_wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    vibration_experiment(reference)
    exp_s = time.perf_counter() - t0 + learn_s
    return {
        "admittance_us": round(adm_us, 2),
        "evaluation_us_per_step": round(eval_us, 2),
        "overhead_us": round(adm_us + eval_us, 2),
        "overhead_goal_us": 10.0,
        "bare_step_us": round(bare * 1e6, 2),
        "run_rtf": round(float(res.record.t[-1]) / run_wall, 2),
        "learn_s": round(learn_s, 2),
        "experiment_vibration_s": round(exp_s, 2),
        "experiment_goal_s": 60.0,
    }


def main(args: argparse.Namespace) -> int:
    print_figures(measure(), as_json=args.json)
    return 0
