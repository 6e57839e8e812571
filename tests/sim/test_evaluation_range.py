"""The force-state evaluation across the fixture's range (0.2-5 Hz): amplitude and
frequency from the TCP's motion, the safety stop's resolution band, shift vs vibration.

Each case is one real run of the reference learned from the six scripted
demonstrations; the estimator never reads the fixture's ground truth.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest

from sim import Cell, Disturbance
from sim.cell.geometry import CellGeometry
from sim.evaluation.evaluator import EvaluationConfig
from sim.execution.executor import ExecutionConfig, Executor


def _executor(reference, onset_phase: float | None = None) -> Executor:
    """An executor on a fresh cell; ``onset_phase``: the vibration's phase when the plug
    engages (the slide starts early, before the plug arrives)."""
    return Executor(Cell(), reference, ExecutionConfig(onset_phase=onset_phase))


def _resolved() -> EvaluationConfig:
    """The default evaluation for the RJ45 cell: the band is the play, 0.4 mm."""
    return EvaluationConfig().resolved(CellGeometry().clearance)


def _run(reference, disturbance):
    return _executor(reference).run(disturbance)


@functools.cache
def _taught_from(seed: int):
    """The reference learned from six scripted demonstrations of another ``seed``."""
    from learning import learn
    from sim.control.reference import Reference
    from sim.teaching.demonstrator import synthesize_many

    return Reference.from_model(learn(synthesize_many(6, seed=seed)))


@pytest.mark.parametrize("freq", [0.3, 0.5, 1.0, 2.0, 4.0])
def test_amplitude_estimate_within_15_percent_once_trusted(reference, freq):
    _check_amplitude_estimate(reference, freq)


def test_slow_estimate_trusted_when_the_first_contact_comes_after_the_slide_started():
    """Taught from other demonstrations (seed 2) the plug first touches the jack's wall
    about 0.25 s after the slide started, 0.3 mm into the rise: the rise is still timed
    from the reference crossing, so the first excursion is judged before the latch."""
    _check_amplitude_estimate(_taught_from(2), 0.3)


@pytest.mark.parametrize("freq", [0.3, 0.4])
def test_slow_first_excursion_trusted_though_the_plug_crosses_its_play_first(freq):
    """Taught from seed 7, the plug crosses its play before the jack's wall carries it:
    the first rise at 0.3 Hz (a quarter period of 0.83 s) is timed as 0.745 s, and the
    latch comes before a second extreme is confirmed (at 0.3 and 0.4 Hz); the first
    excursion must be trusted all the same."""
    _check_amplitude_estimate(_taught_from(7), freq)


def test_a_wobble_before_the_vibration_is_no_extreme_of_it():
    """Taught from seed 14, the plug touches the mouth just before the vibration reaches
    it: a wobble of 0.12 mm on the other side of the reference is confirmed as an
    extreme, and the half swing from it to the first peak read 0.51 mm for 1 mm. The
    first trusted estimate waits for an extreme of the vibration."""
    _check_amplitude_estimate(_taught_from(14), 1.0)


def test_amplitude_estimate_not_below_the_contact_fits_bound():
    """Taught from seed 3, 1 mm at 2.5 Hz: the first half swing falls short by the play
    (0.84 mm) while the contact fit already bounds the amplitude at 0.96 mm; the
    estimate reports the bound."""
    _check_amplitude_estimate(_taught_from(3), 2.5)


def _check_amplitude_estimate(reference, freq: float) -> None:
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.001, frequency=freq))
    rec = res.record
    assert res.outcome == "success"
    # during the insertion: from onset until the latch locks the plug in the jack
    after = (rec.t >= res.summary["onset_s"]) & (rec.t < res.summary["latch_s"])
    trusted = (rec.trust[:, 1] >= 1) & after
    assert trusted.sum() >= 10, "the evaluator never trusted its estimate"
    amp = rec.amplitude[trusted, 1]
    assert np.all(np.abs(amp - 0.001) <= 0.15e-3), (amp.min(), amp.max())
    firm = (rec.trust[:, 1] == 2) & after
    if firm.any():  # a whole period seen: the frequency too
        assert np.median(rec.frequency[firm, 1]) == pytest.approx(freq, rel=0.1)
    # trusted no later than one period (and a quarter, for the confirming retreat)
    first = rec.t[np.argmax(trusted)] - res.summary["onset_s"]
    assert first <= 1.25 / freq


@pytest.mark.parametrize("freq", [0.25, 3.0])
def test_15mm_vibration_stops_within_a_period_before_the_latch(reference, freq):
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.0015, frequency=freq))
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped"
    assert float(s["stop_s"]) - float(s["onset_s"]) <= 1.0 / freq
    assert not s["stop_too_late"] and not s["latch"]
    kinds = [e["kind"] for e in res.record.events]
    assert kinds.index("stop") < kinds.index("hold") < kinds.index("backed_off")
    stop = next(e for e in res.record.events if e["kind"] == "stop")
    assert "vibration amplitude" in stop["reason"] and "along y" in stop["reason"]
    # the summary reports what the stop judged (a stopped run is not "no vibration")
    assert s["stop_kind"] == "amplitude"
    assert float(s["stop_amplitude_m"]) > _resolved().amplitude_threshold
    assert float(s["amplitude_max_m"]) >= float(s["stop_amplitude_m"])


@pytest.mark.parametrize("freq", [0.25, 3.0, 5.0])
def test_1mm_vibration_never_stops(reference, freq):
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.001, frequency=freq))
    assert res.outcome == "success", res.record.events
    assert res.summary["classification"] == "vibration"
    assert res.record.amplitude.max() <= _resolved().amplitude_threshold


@pytest.mark.parametrize("freq", [0.25, 3.0, 5.0])
def test_14mm_vibration_stops_within_one_period(reference, freq):
    """1.4 mm, the top of the resolution band (the limit plus the play): a stop within
    one period of the moment the vibration reaches the plug, before the latch engages."""
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.0014, frequency=freq))
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped", res.record.events
    reached = max(float(s["onset_s"]), float(s["engaged_s"]))
    assert float(s["stop_s"]) - reached <= 1.0 / freq
    assert not s["stop_too_late"] and not s["latch"]


@pytest.mark.parametrize(("freq", "phase"), [(0.2, 2.66), (0.25, 4.49)])
def test_slow_14mm_vibration_met_at_a_displaced_jack_stops_before_the_latch(reference, freq, phase):
    """The slide started before the plug arrived: the plug enters a jack displaced by
    about 1 mm, so its first extreme is short of the jack's by the clearance and its
    half swing reads low. The next extreme, measured from the reference while the
    slow motion rises, is the jack's: the run stops before the latch engages."""
    res = _executor(reference, phase).run(
        Disturbance(kind="vibration", amplitude=0.0014, frequency=freq)
    )
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped", res.record.events
    assert not s["stop_too_late"] and not s["latch"]


@pytest.mark.parametrize(("freq", "phase"), [(1.0, 3.21), (1.5, 1.0)])
def test_14mm_vibration_met_near_the_mouth_stops_within_a_period_and_1mm_does_not(
    reference, freq, phase
):
    """The slide started before the plug arrived; its first extremes in the jack, near
    the mouth, lag the jack's by about 0.25 mm, so a half swing reads low. Deeper the
    plug follows the jack to within 0.08 mm: the extremes measured from the reference
    stop 1.4 mm within a period of engagement, and never 1.0 mm."""
    ex = _executor(reference, phase)
    res = ex.run(Disturbance(kind="vibration", amplitude=0.0014, frequency=freq))
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped", res.record.events
    reached = max(float(s["onset_s"]), float(s["engaged_s"]))
    assert float(s["stop_s"]) - reached <= 1.0 / freq
    assert not s["stop_too_late"]
    res = ex.run(Disturbance(kind="vibration", amplitude=0.001, frequency=freq))
    assert res.outcome == "success", res.record.events


@pytest.mark.parametrize("phase", [1.0, 2.0])
def test_14mm_vibration_dragged_by_the_walls_stops_within_a_period_and_1mm_does_not(
    reference, phase
):
    """At 1.75 Hz the plug is dragged by one wall, then the other, too fast to follow
    the jack: its half swing falls short of the jack's by up to the play. The contact
    fit's second band (1.3-2.6 Hz, points above 1 N) bounds the amplitude from the walls'
    contacts: 1.4 mm stops within a period of engagement, 1.0 mm never."""
    ex = _executor(reference, phase)
    res = ex.run(Disturbance(kind="vibration", amplitude=0.0014, frequency=1.75))
    s: dict[str, Any] = dict(res.summary)
    assert res.outcome == "stopped", res.record.events
    reached = max(float(s["onset_s"]), float(s["engaged_s"]))
    assert float(s["stop_s"]) - reached <= 1.0 / 1.75
    res = ex.run(Disturbance(kind="vibration", amplitude=0.001, frequency=1.75))
    assert res.outcome == "success", res.record.events


def test_1mm_vibration_across_the_latch_does_not_stop():
    """Taught from seed 4, 1.0 mm at 0.5 Hz: the latch's click moves the plug to its
    other wall (0.3 mm); the swing from the extreme before it to the next one is not
    the fixture's, and is forgotten at the click."""
    res = _executor(_taught_from(4), 3.21).run(
        Disturbance(kind="vibration", amplitude=0.001, frequency=0.5)
    )
    assert res.outcome == "success", res.record.events
    assert res.summary["latch"]


def test_3mm_step_shift_is_translation_and_does_not_stop(reference):
    res = _run(reference, Disturbance(kind="shift", shift=0.003))
    assert res.outcome == "success"
    assert res.summary["classification"] == "translation"
    assert not np.any(res.record.classification == 2)


def test_slow_two_sided_motion_is_vibration_once_it_reversed(reference):
    """0.25 Hz: the first excursion lasts a second; after the fixture reverses, the
    axis is never called a translation again."""
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.0008, frequency=0.25))
    rec = res.record
    cls = rec.axis_class[:, 1]
    first_vib = np.argmax(cls == 2)
    assert cls[first_vib] == 2
    assert rec.t[first_vib] - res.summary["onset_s"] <= 0.5 / 0.25
    assert not np.any(cls[first_vib:] == 1)


def test_two_sided_motion_stays_vibration_across_the_latch():
    """Taught from seed 1, 0.8 mm at 0.2 Hz: the motion reverses before the latch; after
    the latch's click (the trackers start again) the axis is still a vibration."""
    res = _run(_taught_from(1), Disturbance(kind="vibration", amplitude=0.0008, frequency=0.2))
    cls = res.record.axis_class[:, 1]
    first_vib = np.argmax(cls == 2)
    assert cls[first_vib] == 2 and res.record.t[first_vib] < res.summary["latch_s"]
    assert not np.any(cls[first_vib:] != 2)


def test_stop_after_the_latch_is_reported_too_late(reference):
    cfg = _resolved()
    assert cfg.amplitude_band == pytest.approx(2.0 * CellGeometry().clearance)
    assert cfg.amplitude_threshold == pytest.approx(0.0012)
    res = _run(reference, Disturbance(kind="vibration", amplitude=0.0014, frequency=0.2))
    s: dict[str, Any] = dict(res.summary)
    # either stopped before the latch, or the report says it came too late
    assert res.outcome == "stopped"
    stop = next(e for e in res.record.events if e["kind"] == "stop")
    assert s["stop_too_late"] == ("too late" in stop["reason"])
    latch_s = s["latch_s"]
    assert s["stop_too_late"] == (latch_s is not None and float(latch_s) <= float(s["stop_s"]))
