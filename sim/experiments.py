"""The paper's experiments, headless: Table 1 under fixture vibration, and a
labelled disturbance sweep that scores the vibration/translation classifier.

Each run uses its own :class:`~sim.cell.Cell`, so runs can go in parallel
threads (MuJoCo and the compiled kernels release the GIL).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from sim.cell import Cell
from sim.disturbance import Disturbance
from sim.errors import InvalidParameter
from sim.execution import ExecutionConfig, ExecutionResult, Executor
from sim.reference import Reference

Progress = Callable[[float], None]
CONTROLLERS = ("admittance", "impedance")


def _run(
    reference: Reference,
    disturbance: Disturbance,
    config: ExecutionConfig,
) -> ExecutionResult:
    return Executor(Cell(), reference, config).run(disturbance)


def _parallel(
    jobs: list[tuple[Disturbance, ExecutionConfig]],
    reference: Reference,
    progress: Progress | None,
    workers: int,
) -> list[ExecutionResult]:
    done = 0
    results: list[ExecutionResult | None] = [None] * len(jobs)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = {pool.submit(_run, reference, d, c): i for i, (d, c) in enumerate(jobs)}
        for fut, i in futures.items():
            results[i] = fut.result()
            done += 1
            if progress is not None:
                progress(done / len(jobs))
    return [r for r in results if r is not None]


def table_row(freq_hz: float, controller: str, result: ExecutionResult) -> dict[str, object]:
    """One row of Table 1: average force components over the insertion [N], peak |F|."""
    s = result.summary
    avg = s["avg_force_n"]
    avg_abs = s["avg_abs_force_n"]
    assert isinstance(avg, list) and isinstance(avg_abs, list)
    return {
        "freq_hz": float(freq_hz),
        "controller": controller,
        "avg_fx": float(avg[0]),
        "avg_fy": float(avg[1]),
        "avg_fz": float(avg[2]),
        "avg_abs_fy": float(avg_abs[1]),
        "peak_f": float(s["peak_force_n"]),  # type: ignore[arg-type]
        "success": bool(s["success"]),
        "stopped": bool(s["stopped"]),
        "classification": s["classification"],
    }


def vibration_experiment(
    reference: Reference,
    *,
    freqs: Sequence[float] = (0.5, 1.0, 1.5),
    amplitude: float = 0.001,
    config: ExecutionConfig | None = None,
    progress: Progress | None = None,
    workers: int = 2,
) -> dict[str, object]:
    """Insert under Y vibration at each frequency (shift 0, R_c = 1), with admittance and,
    as the baseline, impedance only (same inner gains, same expected-force feedforward).

    Returns ``{"rows": [...], "results": {(freq, controller): ExecutionResult}}``.
    """
    if not freqs:
        raise InvalidParameter("freqs must name at least one frequency [Hz]")
    base = config or ExecutionConfig()
    base = replace(base, admittance=replace(base.admittance, rc=1.0))
    keys, jobs = [], []
    for f in freqs:
        dist = Disturbance(kind="vibration", amplitude=amplitude, frequency=float(f))
        for ctrl in CONTROLLERS:
            keys.append((float(f), ctrl))
            jobs.append((dist, replace(base, use_admittance=ctrl == "admittance")))
    results = _parallel(jobs, reference, progress, workers)
    rows = [table_row(f, c, r) for (f, c), r in zip(keys, results, strict=True)]
    return {
        "rows": rows,
        "results": dict(zip(keys, results, strict=True)),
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
) -> dict[str, object]:
    """Run every sweep case with admittance; score the classification.

    A case's classification is the most severe class seen after the plug
    engaged (vibration > translation > none).
    """
    cfg = config or ExecutionConfig()
    cases = sweep_cases()
    results = _parallel([(d, cfg) for _, _, d in cases], reference, progress, workers)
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
