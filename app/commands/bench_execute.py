"""``lfd-studio bench execute``: what admittance execution costs per control step.

Figures (one JSON object):
    admittance_us: the per-step outer loop (wrist force, admittance law,
        evaluation window, deviation extremes for the swing tracker) [us], timed
        by calling it as the control loop does, in contact.
    evaluation_us_per_step: the force-state evaluation at 100 Hz (states, classes,
        swing tracker, amplitude and frequency), amortised over the 10 control
        steps of each tick [us], on a vibrating deviation.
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
from sim.execution import Executor
from sim.experiments import vibration_experiment
from sim.reference import Reference


def _best(fn, reps: int = 5) -> float:
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure() -> dict[str, float]:
    from learning import learn
    from sim.demonstrator import synthesize_many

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
    ev = session.evaluator
    ev.push(np.array([0.0, 0.0, 1.0]))  # in contact: the swing tracker runs
    # a 1 mm, 1 Hz swing along y, one sample per tick (the worst case folds 10 more)
    devs = [np.array([0.0, 1e-3 * np.sin(2 * np.pi * 0.01 * k), 0.0]) for k in range(ticks)]

    def ticks_once() -> None:
        for k in range(ticks):
            ev.fold(devs[k], zero, st.time + k * 0.01)
            ev.assess(st.time + k * 0.01, zero, zero, devs[k])

    t_eval = _best(ticks_once)
    eval_us = t_eval / ticks / session.ticks * 1e6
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
