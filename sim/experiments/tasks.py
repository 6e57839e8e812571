"""The tasks experiment: one pipeline, many parts. Teach, learn, execute, per task.

For each task, :func:`task_experiment` synthesises six scripted demonstrations
(seeds ``seed .. seed + 5``) in a cell of that task, learns the reference from them
(SMMD-DTW + GMM/GMR, the paper's defaults) and executes it with admittance control
under the cases of :data:`CASES`, each in its own cell:

- ``nominal``: no disturbance;
- ``vib_0.5hz``, ``vib_1hz``, ``vib_1.5hz``: 1 mm in Y, the paper's vibrations;
- ``shift_2mm``: a 2 mm step of the fixture in Y (a translation, never a stop);
- ``over_band``: limit + band + 0.1 mm at 1 Hz, with the amplitude limit at 1.0 mm and
  the band the task's play across its opening (``2 x task.clearance``): the safety
  stop must always stop at limit + band, so this case must stop.

It then runs Table 1 (:func:`sim.experiments.vibration.vibration_experiment`, the same
three frequencies, admittance against impedance only) and reports its spread (the
relative range of the admittance's mean |FY| across the frequencies) and its p95 ratio
(the largest, over the frequencies, admittance p95 |FY| / impedance p95 |FY|).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from sim.cell.state import CellConfig
from sim.cell.task import Task
from sim.control.reference import Reference
from sim.evaluation.config import EvaluationConfig
from sim.execution.executor import ExecutionConfig, ExecutionResult, Executor
from sim.experiments.vibration import vibration_experiment
from sim.teaching.demonstrator import synthesize_many

__all__ = ["AMPLITUDE_LIMIT_MM", "CASES", "DEMOS", "case_disturbances", "task_experiment"]

#: The cases of every task, in the order of a row's ``cases``.
CASES = ("nominal", "vib_0.5hz", "vib_1hz", "vib_1.5hz", "shift_2mm", "over_band")
#: Scripted demonstrations per task.
DEMOS = 6
#: The safety stop's amplitude limit in every case [mm] (never stop at or below it).
AMPLITUDE_LIMIT_MM = 1.0
#: How far above limit + band the ``over_band`` vibration is [mm].
OVER_BAND_MM = 0.1
#: Table 1's frequencies [Hz] and amplitude [m].
FREQS = (0.5, 1.0, 1.5)
_AMPLITUDE_M = 0.001
Progress = Callable[[float], None]


def case_disturbances(task: Task) -> dict[str, Disturbance]:
    """Each case's fixture disturbance for ``task`` (see the module)."""
    over = (AMPLITUDE_LIMIT_MM + 2.0 * task.clearance * 1e3 + OVER_BAND_MM) * 1e-3
    cases = {"nominal": Disturbance()}
    for f, name in zip(FREQS, CASES[1:4], strict=True):
        cases[name] = Disturbance(kind="vibration", amplitude=_AMPLITUDE_M, frequency=f)
    cases["shift_2mm"] = Disturbance(kind="shift", shift=0.002)
    cases["over_band"] = Disturbance(kind="vibration", amplitude=over, frequency=1.0)
    return cases


def _execute(
    task: Task, reference: Reference, jobs: Sequence[Disturbance], workers: int
) -> list[ExecutionResult]:
    config = ExecutionConfig(
        evaluation=EvaluationConfig.with_limits(amplitude_limit_mm=AMPLITUDE_LIMIT_MM)
    )

    def run(d: Disturbance) -> ExecutionResult:
        return Executor(Cell(CellConfig(task=task)), reference, config).run(d)

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        return list(pool.map(run, jobs))


def _table1_figures(table: dict[str, Any]) -> tuple[float, float]:
    """(spread, p95 ratio) of a Table 1 result (see the module)."""
    rows: Any = table["rows"]
    spread = float(table["spread"]["admittance"]["avg_abs_fy"]["relative"])  # type: ignore[index]
    p95 = {(r["freq_hz"], r["controller"]): float(r["p95_abs_fy"]) for r in rows}
    ratios = [
        p95[(f, "admittance")] / p95[(f, "impedance")]
        for f, c in p95
        if c == "impedance" and p95[(f, c)] > 0
    ]
    return spread, max(ratios) if ratios else 0.0


def task_experiment(
    task: Task,
    *,
    seed: int = 0,
    trials: int = 1,
    workers: int = 2,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Teach (scripted), learn and execute ``task`` under every case, then Table 1.

    ``trials``: Table 1's trials per frequency (seeded onset phases); ``workers``:
    threads that execute in parallel, each run in its own cell; ``progress(fraction)``
    after each stage.

    Returns the row ``{"task", "clearance_mm", "band_mm", "cases": {case: "success" |
    "stopped" | "failed"}, "peak_force_n", "spread", "p95_ratio"}`` (``peak_force_n``:
    the largest |F| [N] over the cases) and, under
    ``"detail"``, the demonstrations' success, each case's peak |F| [N] and stop
    reason, and Table 1's rows.
    """

    def report(fraction: float) -> None:
        if progress is not None:
            progress(fraction)

    from learning import learn

    cell = Cell(CellConfig(task=task))
    demos = synthesize_many(DEMOS, seed=seed, cell=cell)
    report(0.25)
    model = learn(demos)
    reference = Reference.from_model(model, dt=cell.config.timestep)
    report(0.35)
    disturbances = case_disturbances(task)
    results = _execute(task, reference, list(disturbances.values()), workers)
    report(0.6)
    table = vibration_experiment(
        reference,
        freqs=FREQS,
        amplitude=_AMPLITUDE_M,
        trials=trials,
        seed=seed,
        workers=workers,
        task=task,
        progress=lambda f: report(0.6 + 0.4 * f),
    )
    spread, p95_ratio = _table1_figures(table)
    outcomes = {name: r.outcome for name, r in zip(disturbances, results, strict=True)}
    peaks = {
        name: float(r.summary["peak_force_n"])  # type: ignore[arg-type]
        for name, r in zip(disturbances, results, strict=True)
    }
    stops: dict[str, str | None] = {}
    for name, r in zip(disturbances, results, strict=True):
        events: Any = r.summary["events"]
        stops[name] = next((e["reason"] for e in events if e["kind"] == "stop"), None)
    row = {
        "task": task.name,
        "clearance_mm": round(task.clearance * 1e3, 4),
        "band_mm": round(2.0 * task.clearance * 1e3, 4),
        "cases": outcomes,
        "peak_force_n": round(max(peaks.values()), 3),
        "spread": round(spread, 4),
        "p95_ratio": round(p95_ratio, 4),
    }
    detail = {
        "demos_success": [bool(d.success) for d in demos],
        "peak_force_n": {k: round(v, 3) for k, v in peaks.items()},
        "stop_reason": stops,
        "over_band_mm": round(disturbances["over_band"].amplitude * 1e3, 4),
        "table1": table["rows"],
    }
    return {**row, "detail": detail}
