"""Admittance execution of a reference learned from six scripted demonstrations:
the paper's vibration experiment, the safety stop, classification, the dry run."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from sim import Cell, Disturbance, InvalidParameter, UnsafeReference
from sim.control.reference import Reference
from sim.execution.executor import ExecutionConfig, Executor
from sim.execution.forcefield import ForceField
from sim.experiments.vibration import vibration_experiment


@pytest.fixture(scope="module")
def vibration_table(reference):
    """Table 1 as the paper reports it: four seeded trials per frequency."""
    return vibration_experiment(reference, freqs=(0.5, 1.0, 1.5), amplitude=0.001, trials=4)


def test_reference_is_safe_by_the_dry_run(reference) -> None:
    dry = ForceField(Cell(), reference).dry_run()
    assert dry.safe, dry.reasons
    assert dry.min_clearance > -0.0005


def test_vibration_1mm_all_succeed_with_admittance_and_fy_stays_consistent(vibration_table):
    rows = [r for r in vibration_table["rows"] if r["controller"] == "admittance"]
    assert [r["freq_hz"] for r in rows] == [0.5, 1.0, 1.5]
    assert all(r["success"] and not r["stopped"] for r in rows)
    fy = np.array([r["avg_abs_fy"] for r in rows])
    assert (fy.max() - fy.min()) <= 0.1 * fy.mean()
    assert vibration_table["spread"]["admittance"]["avg_abs_fy"]["relative"] <= 0.1
    for r in rows:
        assert r["trials"] == 4 and r["avg_abs_fy_std"] > 0
        for res in vibration_table["trials"][(r["freq_hz"], "admittance")]:
            assert res.record.latch[-1] == 1.0
            assert res.record.depth[-1] >= 0.014


def test_admittance_p95_fy_is_at_most_06_of_impedance_only(vibration_table):
    by = {(r["freq_hz"], r["controller"]): r for r in vibration_table["rows"]}
    for f in (0.5, 1.0, 1.5):
        adm, imp = by[(f, "admittance")], by[(f, "impedance")]
        assert adm["p95_abs_fy"] <= 0.6 * imp["p95_abs_fy"], f
        assert set(adm) >= {"avg_abs_fy", "avg_fy", "p95_abs_fy", "avg_fy_std"}


def test_trials_meet_the_insertion_at_different_phases(vibration_table):
    phases = vibration_table["phases"]
    assert len(phases) == 4 and len(set(phases)) == 4
    assert all(0.0 <= p < 2 * np.pi for p in phases)
    onsets = [r.summary["onset_s"] for r in vibration_table["trials"][(1.0, "admittance")]]
    engaged = [r.summary["engaged_s"] for r in vibration_table["trials"][(1.0, "admittance")]]
    assert len(set(onsets)) == 4 and all(o <= e for o, e in zip(onsets, engaged, strict=True))


def test_admittance_peak_force_is_lower_than_impedance_only(vibration_table):
    by = {(r["freq_hz"], r["controller"]): r for r in vibration_table["rows"]}
    for f in (0.5, 1.0, 1.5):
        assert by[(f, "admittance")]["peak_f"] < by[(f, "impedance")]["peak_f"], f


def test_1mm_1hz_vibration_is_classified_as_vibration(vibration_table):
    res = vibration_table["results"][(1.0, "admittance")]
    assert res.summary["classification"] == "vibration"
    assert res.summary["frequency_estimate_hz"] == pytest.approx(1.0, rel=0.15)
    assert res.summary["amplitude_estimate_m"] == pytest.approx(0.001, rel=0.2)


def test_2mm_vibration_stops_safely_within_2s_of_onset(reference):
    cfg = ExecutionConfig()
    res = Executor(Cell(), reference, cfg).run(
        Disturbance(kind="vibration", amplitude=0.002, frequency=1.0)
    )
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped" and s["stopped"]
    assert float(s["stop_s"]) - float(s["onset_s"]) <= 2.0
    stops = [e for e in res.record.events if e["kind"] == "stop"]
    assert len(stops) == 1 and "vibration amplitude" in stops[0]["reason"]
    assert stops[0]["t"] == pytest.approx(s["stop_s"], abs=0.02)
    assert np.linalg.norm(res.record.force, axis=1).max() <= cfg.evaluation.force_limit
    kinds = [e["kind"] for e in res.record.events]
    assert kinds.index("stop") < kinds.index("hold") < kinds.index("backed_off")


@pytest.mark.parametrize(
    ("disturbance", "expected"),
    [
        (Disturbance(kind="shift", shift=0.002), "translation"),
        (Disturbance(), "none"),
    ],
)
def test_shift_is_translation_and_nothing_is_none(reference, disturbance, expected):
    res = Executor(Cell(), reference).run(disturbance)
    assert res.summary["classification"] == expected
    assert res.outcome == "success"


def test_reference_pushed_into_the_jack_wall_is_refused(reference):
    cell = Cell()
    depth = cell.mouth_position()[2] - reference.position[:, 2]
    pushed = reference.position + np.where(depth[:, None] > 0.003, [0.0, 0.0015, 0.0], 0.0)
    bad = Reference(
        t=reference.t,
        position=pushed,
        position_cov=reference.position_cov,
        force=reference.force,
        force_cov=reference.force_cov,
    )
    dry = ForceField(cell, bad).dry_run()
    assert not dry.safe
    assert "penetrate" in dry.reasons[0] and "jack" in dry.reasons[0]
    with pytest.raises(UnsafeReference, match="penetrate"):
        dry.raise_if_unsafe()
    pts, field = ForceField(cell, bad).grid(n=5)
    assert pts.shape == field.shape == (25, 3) and np.all(np.isfinite(field))


def test_user_stop_ends_the_run_as_stopped(reference):
    ev = threading.Event()
    seen = []

    def progress(f: float) -> None:
        seen.append(f)
        if f > 0.3:
            ev.set()

    res = Executor(Cell(), reference).run(progress=progress, stop_event=ev)
    assert res.outcome == "stopped"
    assert any(e["reason"] == "stopped by the user" for e in res.record.events)
    assert seen[-1] == 1.0


def test_run_record_is_complete_and_at_the_record_rate(reference):
    res = Executor(Cell(), reference).run(
        Disturbance(kind="vibration", amplitude=0.001, frequency=1.0)
    )
    rec = res.record
    dt = np.diff(rec.t)
    assert dt.mean() == pytest.approx(0.01, rel=0.01)
    n = rec.t.shape[0]
    for name in (
        "reference",
        "command",
        "position",
        "force",
        "expected_force",
        "state",
        "changes",
        "axis_class",
        "rc",
        "amplitude",
        "frequency",
    ):
        assert rec.traces[name].shape == (n, 3), name
        assert np.all(np.isfinite(rec.traces[name])), name
    assert set(np.unique(rec.state)) <= {-1.0, 0.0, 1.0}
    assert rec.rc.min() >= 0.0 and rec.rc.max() <= 1.0
    assert rec.rc[:, 1].min() < 1.0  # the weight adapted along the vibrating axis
    js = rec.to_json(stride=10)
    assert len(js["t"]) == len(rec.t[::10]) and js["events"]


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Disturbance(kind="vibration", amplitude=0.006, frequency=1.0), "amplitude"),
        (lambda: Disturbance(kind="vibration", amplitude=0.001, frequency=-1.0), "frequency"),
        (lambda: ExecutionConfig(record_rate=0.0), "record_rate"),
        (lambda: ExecutionConfig(onset="later"), "onset"),  # type: ignore[arg-type]
    ],
)
def test_bad_execution_input_is_refused(make, match):
    with pytest.raises(InvalidParameter, match=match):
        make()


def test_reference_with_nan_is_refused(reference):
    pos = reference.position.copy()
    pos[10, 2] = np.nan
    with pytest.raises(InvalidParameter, match="NaN"):
        Reference(
            t=reference.t,
            position=pos,
            position_cov=reference.position_cov,
            force=reference.force,
            force_cov=reference.force_cov,
        )
