"""Experiments, headless: the paper's Table 1 and the disturbance sweep
(:mod:`sim.experiments.vibration`), generalisation to new jack poses, and robustness
sweeps with their axes; the tasks experiment (:mod:`sim.experiments.tasks`: the pipeline
on every task) and a sweep's cases on one task's cells (:mod:`sim.experiments.task_sweep`).

Every other room may be imported here; nothing below imports this room. The modules
that need :mod:`learning` load it on use, so this package imports nothing eagerly.
"""
