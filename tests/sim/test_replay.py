"""The safety stop's band criterion on recorded traces, without MuJoCo.

``tests/data/stop_traces.npz`` holds the evaluator's inputs of a stop table's runs
(``scripts/record_traces.py``: references taught from demonstration seeds 0 and 9, 16
frequencies, 1.0 and 1.4 mm, the plain onset and a phase lead). Each row replays through
a fresh evaluator with the default configuration for the RJ45 cell: a run at or below
the limit never stops, one at or above the band's top stops within one period of
reaching the plug and before the latch. A failure lists every case that moved, so a
change to one rule shows at once what it does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim import load_task
from sim.cell.geometry import CellGeometry
from sim.evaluation.config import EvaluationConfig
from sim.evaluation.replay import Replay, RunTrace, load_traces, replay, stop_in_time

#: every recorded set (``stop_traces.npz``: RJ45; ``stop_traces_<task>.npz``: other tasks)
TRACES = sorted((Path(__file__).resolve().parents[1] / "data").glob("stop_traces*.npz"))


def _case(meta: dict[str, object]) -> str:
    phase = meta["phase_rad"]
    lead = "none" if phase is None else f"{float(phase):.3f}"  # type: ignore[arg-type]
    amp, freq = meta["amplitude_mm"], meta["frequency_hz"]
    return f"seed {meta['demo_seed']} {amp:g} mm at {freq:g} Hz, lead {lead}"


def _config(meta: dict[str, object]) -> EvaluationConfig:
    """The default evaluation for the run's task (a trace that names none is RJ45's)."""
    task = load_task(meta.get("task"))  # type: ignore[arg-type]
    return EvaluationConfig().resolved(
        task.clearance, latch=task.has_latch, friction=task.geometry.friction
    )


@pytest.fixture(scope="module")
def config() -> EvaluationConfig:
    return EvaluationConfig().resolved(CellGeometry().clearance)


@pytest.fixture(scope="module")
def replays() -> list[tuple[RunTrace, Replay]]:
    """Every row replayed through its end (the first stop kept)."""
    traces = [tr for path in TRACES for tr in load_traces(path)]
    return [(tr, replay(tr, _config(tr.meta), through=True)) for tr in traces]


def test_the_set_covers_both_sides_of_the_band(replays, config):
    limit, top = config.amplitude_limit, config.amplitude_limit + config.amplitude_band
    amps = {float(tr.meta["amplitude_mm"]) * 1e-3 for tr, _ in replays}  # type: ignore[arg-type]
    assert any(a <= limit + 1e-12 for a in amps) and any(a >= top - 1e-12 for a in amps)
    assert len({float(tr.meta["frequency_hz"]) for tr, _ in replays}) >= 10  # type: ignore[arg-type]


def test_no_run_at_or_below_the_limit_stops(replays):
    moved = [
        f"{_case(tr.meta)}: stopped at {r.stop_s:.3f} s, {r.stop.amplitude * 1e3:.3f} mm judged"
        for tr, r in replays
        if float(tr.meta["amplitude_mm"]) * 1e-3 <= _config(tr.meta).amplitude_limit + 1e-12  # type: ignore[arg-type]
        and r.stop is not None
    ]
    assert not moved, "\n".join(moved)


def _top(meta: dict[str, object]) -> float:
    cfg = _config(meta)
    return cfg.amplitude_limit + cfg.amplitude_band  # type: ignore[operator]


def test_every_run_at_or_above_the_band_top_stops_in_time(replays):
    moved = [
        f"{_case(tr.meta)}: "
        + ("no stop" if r.stop is None else f"stop at {r.stop_s:.3f} s is late")
        + f", {r.judged.max() * 1e3:.3f} mm judged at most"
        for tr, r in replays
        if float(tr.meta["amplitude_mm"]) * 1e-3 >= _top(tr.meta) - 1e-12  # type: ignore[arg-type]
        and not stop_in_time(tr.meta, r.stop_s)
    ]
    assert not moved, "\n".join(moved)


def test_a_replay_judges_what_the_run_judged(replays):
    """The harness is faithful: per tick the largest amplitude judged on the jack's
    lateral axes equals the recorded run's to within the set's quantisation (a change
    to a rule moves these too: record the set again with ``scripts/record_traces.py``).
    The wall rule (``sim.evaluation.drag``) compares forces with thresholds, and the
    set's 0.1 mN quantum can move a push across one: a few microns of judged amplitude,
    a tenth of the smallest band."""
    worst = {_case(tr.meta): float(np.abs(r.judged - tr.judged).max()) for tr, r in replays}
    off = {case: d for case, d in worst.items() if d > 1e-5}
    assert not off, off


def test_a_stop_reports_the_amplitude_it_judged(replays):
    stops = [(tr, r.stop) for tr, r in replays if r.stop is not None]
    assert stops and all(s.kind == "amplitude" for _, s in stops)
    assert all(s.amplitude > _config(tr.meta).amplitude_threshold for tr, s in stops)
