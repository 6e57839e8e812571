"""Sweep backends: the same rows on serial, process and Ray; a killed worker; a stop.

Real worker processes (spawn), real SIGKILL, a real local Ray cluster (skipped
only when the ``ray`` extra is not installed; CI installs it).
"""

from __future__ import annotations

import importlib.util
import threading
import time

import pytest

from app.runtime.sweep_backends import run_cases
from app.runtime.sweep_run import CaseDone, SweepRun
from app.runtime.worker_tasks import sweep_model
from app.runtime.workers import WorkerPool
from sim.experiments.sweep import SweepDesign
from tests.app.conftest import kill_busy

#: 3 amplitudes x 2 frequencies x 2 controllers x 2 seeds = 24 cases, from the jack's mouth.
DESIGN_24 = {
    "grid": {
        "amplitude_mm": [0.5, 1.0, 2.0],
        "frequency_hz": [0.5, 1.5],
        "controller": ["admittance", "impedance"],
        "seed": [0, 1],
    },
    "seed": 3,
    "start_s": 5.2,
}


@pytest.fixture(scope="module")
def model(learned_model):
    return sweep_model(learned_model)


def test_the_same_design_gives_identical_rows_on_every_backend(model):
    design = SweepDesign.from_dict(DESIGN_24)
    assert len(design) == 24
    serial = run_cases("serial", SweepRun(model=model, cases=design.cases()))
    assert [r["index"] for r in serial] == list(range(24))
    assert {r["outcome"] for r in serial} <= {"success", "stopped", "failed"}
    assert len({r["outcome"] for r in serial}) > 1, "the design should map a boundary"
    # The process backend gets the cases in another order: rows depend on the case alone.
    shuffled = design.cases(list(range(23, -1, -1)))
    process = run_cases("process", SweepRun(model=model, cases=shuffled, workers=2))
    assert process == serial
    if importlib.util.find_spec("ray") is None:
        pytest.skip("the ray extra is not installed (pip install 'lfd-studio[ray]')")
    ray = run_cases("ray", SweepRun(model=model, cases=design.cases(), workers=2))
    assert ray == serial


def test_a_worker_killed_mid_case_costs_one_retry_then_an_error_row(model):
    design = SweepDesign.from_dict({"grid": {"amplitude_mm": [0.5], "frequency_hz": [1.0, 1.5]}})
    pool = WorkerPool(1, warm="app.runtime.worker_tasks:warm")
    killed: list[int] = []
    killer = threading.Thread(target=kill_busy, args=(pool.busy_pids, 2, killed))
    killer.start()
    attempts: dict[int, int] = {}

    def on_row(done: CaseDone) -> None:
        attempts[done.row["index"]] = done.attempts

    try:
        rows = run_cases(
            "process", SweepRun(model=model, cases=design.cases(), pool=pool, on_row=on_row)
        )
    finally:
        killer.join(10)
        pool.close()
    assert len(killed) == 2
    assert [r["index"] for r in rows] == [0, 1]
    assert rows[0]["outcome"] == "error" and attempts[0] == 2
    assert "the worker died 2 times" in rows[0]["error"] and "exit code -9" in rows[0]["error"]
    assert rows[1]["outcome"] in ("success", "stopped", "failed") and attempts[1] == 1
    assert rows[1] == run_cases("serial", SweepRun(model=model, cases=[design.case(1)]))[0]


def test_a_stop_ends_the_sweep_within_two_seconds_and_keeps_finished_cases(model):
    design = SweepDesign.from_dict(
        {"grid": {"amplitude_mm": [0.5, 1.0], "frequency_hz": [0.5, 1.0, 1.5, 2.0, 2.5]}}
    )
    stop = threading.Event()
    seen: list[dict] = []
    stopped_at: list[float] = []

    def on_row(done: CaseDone) -> None:
        seen.append(done.row)
        if not stop.is_set():
            stop.set()
            stopped_at.append(time.monotonic())

    rows = run_cases(
        "process",
        SweepRun(
            model=model, cases=design.cases(), on_row=on_row, should_stop=stop.is_set, workers=2
        ),
    )
    took = time.monotonic() - stopped_at[0]
    assert took < 2.0, f"the sweep took {took:.2f} s to stop"
    assert 1 <= len(rows) < len(design)
    assert rows == sorted(seen, key=lambda r: r["index"])
