"""The paper's experiments, headless: Table 1 under fixture vibration, and a
labelled disturbance sweep that scores the vibration/translation classifier.

Each run uses its own :class:`~sim.cell.core.Cell`, so runs can go in parallel
threads (MuJoCo and the compiled kernels release the GIL).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from typing import Any

import numpy as np

from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from sim.cell.state import CellConfig
from sim.cell.task import Task
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.evaluation.evaluator import CLASS_NAMES
from sim.execution.executor import ExecutionConfig, ExecutionResult, Executor
from sim.execution.summary import force_figures

Progress = Callable[[float], None]
CONTROLLERS = ("admittance", "impedance")


def _run(
    reference: Reference,
    disturbance: Disturbance,
    config: ExecutionConfig,
    task: Task | None = None,
) -> ExecutionResult:
    cell = Cell() if task is None else Cell(CellConfig(task=task))
    return Executor(cell, reference, config).run(disturbance)


def _parallel(
    jobs: list[tuple[Disturbance, ExecutionConfig]],
    reference: Reference,
    progress: Progress | None,
    workers: int,
    task: Task | None = None,
) -> list[ExecutionResult]:
    done = 0
    results: list[ExecutionResult | None] = [None] * len(jobs)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = {pool.submit(_run, reference, d, c, task): i for i, (d, c) in enumerate(jobs)}
        for fut, i in futures.items():
            results[i] = fut.result()
            done += 1
            if progress is not None:
                progress(done / len(jobs))
    return [r for r in results if r is not None]


#: Table 1's figures (per row: the mean over the trials, and ``<key>_std``).
FIGURES = ("avg_fx", "avg_fy", "avg_fz", "avg_abs_fy", "p95_abs_fy", "peak_f")


def trial_figures(result: ExecutionResult) -> dict[str, float]:
    """One trial's Table 1 figures over its vibration window [N]."""
    s = result.summary
    win: Any = s["vibration_window"] or force_figures(result.record, s["engaged_s"], None)  # type: ignore[arg-type]
    avg = win["avg_f"]
    return {
        "avg_fx": float(avg[0]),
        "avg_fy": float(win["avg_fy"]),
        "avg_fz": float(avg[2]),
        "avg_abs_fy": float(win["avg_abs_fy"]),
        "p95_abs_fy": float(win["p95_abs_fy"]),
        "peak_f": float(s["peak_force_n"]),  # type: ignore[arg-type]
    }


def table_row(
    freq_hz: float, controller: str, results: Sequence[ExecutionResult]
) -> dict[str, object]:
    """One row of Table 1: each figure's mean over the trials and its standard deviation
    (``<figure>_std``) [N]; success and stop over all trials."""
    figs = [trial_figures(r) for r in results]
    row: dict[str, object] = {"freq_hz": float(freq_hz), "controller": controller}
    for k in FIGURES:
        v = np.array([f[k] for f in figs])
        row[k] = float(v.mean())
        row[f"{k}_std"] = float(v.std(ddof=1)) if v.size > 1 else 0.0
    classes = [str(r.summary["classification"]) for r in results]
    row.update(
        trials=len(results),
        success=all(bool(r.summary["success"]) for r in results),
        stopped=any(bool(r.summary["stopped"]) for r in results),
        classification=max(classes, key=CLASS_NAMES.index),
    )
    return row


def spread(rows: Sequence[dict[str, object]], controller: str, key: str) -> dict[str, float]:
    """Spread of ``key`` across frequencies for one controller: max - min [N], its
    mean [N] and their ratio."""
    v = np.array([float(r[key]) for r in rows if r["controller"] == controller])  # type: ignore[arg-type]
    mean = float(np.mean(np.abs(v)))
    rng = float(v.max() - v.min())
    return {"range": rng, "mean": float(v.mean()), "relative": rng / mean if mean > 0 else 0.0}


def trial_phases(trials: int, seed: int) -> list[float]:
    """Seeded vibration phases at onset [rad], one per trial, spread over the cycle
    (trial ``i`` draws within ``[2 pi i / n, 2 pi (i + 1) / n)``)."""
    rng = np.random.default_rng(seed)
    return [float(2.0 * np.pi * (i + rng.random()) / trials) for i in range(trials)]


def vibration_experiment(
    reference: Reference,
    *,
    freqs: Sequence[float] = (0.5, 1.0, 1.5),
    amplitude: float = 0.001,
    trials: int = 1,
    seed: int = 0,
    config: ExecutionConfig | None = None,
    progress: Progress | None = None,
    workers: int = 2,
    task: Task | None = None,
) -> dict[str, object]:
    """Insert under Y vibration at each frequency (shift 0, R_c = 1), with admittance and,
    as the baseline, impedance only (same inner gains, same expected-force feedforward).

    Each frequency runs ``trials`` times, each with its own seeded phase at onset
    (:func:`trial_phases`; the same phases for both controllers); rows report the
    mean and standard deviation over the trials (the paper's Table 1 averages four).
    Each run builds its own cell of ``task`` (None: the default, RJ45).

    Returns ``{"rows": [...], "spread": {controller: {figure: ...}}, "results":
    {(freq, controller): first trial's ExecutionResult}, "trials": {(freq, controller):
    [ExecutionResult, ...]}, "phases": [...]}``.
    """
    if not freqs:
        raise InvalidParameter("freqs must name at least one frequency [Hz]")
    if not 1 <= trials <= 50:
        raise InvalidParameter(f"trials must be within [1, 50], got {trials}")
    base = config or ExecutionConfig()
    base = replace(base, admittance=replace(base.admittance, rc=1.0))
    phases = trial_phases(trials, seed)
    keys, jobs = [], []
    for f in freqs:
        dist = Disturbance(kind="vibration", amplitude=amplitude, frequency=float(f))
        for ctrl in CONTROLLERS:
            for ph in phases:
                keys.append((float(f), ctrl))
                cfg = replace(base, use_admittance=ctrl == "admittance", onset_phase=ph)
                jobs.append((dist, cfg))
    results: dict[tuple[float, str], list[ExecutionResult]] = {}
    for key, r in zip(keys, _parallel(jobs, reference, progress, workers, task), strict=True):
        results.setdefault(key, []).append(r)
    rows = [table_row(f, c, rs) for (f, c), rs in results.items()]
    spreads = {
        c: {k: spread(rows, c, k) for k in ("avg_abs_fy", "avg_fy", "p95_abs_fy")}
        for c in CONTROLLERS
    }
    return {
        "rows": rows,
        "spread": spreads,
        "results": {k: rs[0] for k, rs in results.items()},
        "trials": results,
        "phases": phases,
        "amplitude_m": amplitude,
    }


def sweep_cases() -> list[tuple[str, str, Disturbance]]:
    """The labelled sweep: (name, expected class, disturbance)."""
    cases = [("none", "none", Disturbance())]
    for mm in (0.5, 1.0, 2.0):
        cases.append(
            (f"shift {mm:g} mm", "translation", Disturbance(kind="shift", shift=mm * 1e-3))
        )
    for hz in (0.5, 1.0, 1.5):
        for mm in (0.5, 1.0, 2.0, 3.0):
            cases.append(
                (
                    f"vibration {hz:g} Hz {mm:g} mm",
                    "vibration",
                    Disturbance(kind="vibration", amplitude=mm * 1e-3, frequency=hz),
                )
            )
    return cases


def disturbance_sweep(
    reference: Reference,
    *,
    config: ExecutionConfig | None = None,
    progress: Progress | None = None,
    workers: int = 2,
    task: Task | None = None,
) -> dict[str, object]:
    """Run every sweep case with admittance, each in its own cell of ``task`` (None:
    RJ45); score the classification.

    A case's classification is the most severe class seen after the plug
    engaged (vibration > translation > none).
    """
    cfg = config or ExecutionConfig()
    cases = sweep_cases()
    results = _parallel([(d, cfg) for _, _, d in cases], reference, progress, workers, task)
    out = []
    for (name, label, dist), r in zip(cases, results, strict=True):
        s = r.summary
        out.append(
            {
                "case": name,
                "kind": dist.kind,
                "amplitude_mm": dist.amplitude * 1e3,
                "frequency_hz": dist.frequency,
                "shift_mm": dist.shift * 1e3,
                "expected": label,
                "classification": s["classification"],
                "correct": s["classification"] == label,
                "amplitude_estimate_mm": round(float(s["amplitude_estimate_m"]) * 1e3, 3),  # type: ignore[arg-type]
                "frequency_estimate_hz": round(float(s["frequency_estimate_hz"]), 3),  # type: ignore[arg-type]
                "outcome": r.outcome,
            }
        )
    accuracy = float(np.mean([c["correct"] for c in out]))
    return {"cases": out, "accuracy": accuracy}
