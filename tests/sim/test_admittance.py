"""The admittance law matches its closed-form response; the evaluation's parameters
validate; the swing tracker times each extreme's rise."""

from __future__ import annotations

import numpy as np
import pytest

from sim import CellGeometry, InvalidParameter
from sim.control.admittance import Admittance, AdmittanceConfig
from sim.evaluation.config import EvaluationConfig
from sim.evaluation.evaluator import ForceStateEvaluator


def test_step_force_error_matches_the_closed_form_of_the_discrete_law() -> None:
    """Single axis (x), no contact: a constant force error e from rest gives
    delta_k = (e / K) (1 - a^k), a = (D/dt) / (K + D/dt)."""
    k, d, dt, e = 300.0, 5.0, 0.001, 0.8
    cfg = AdmittanceConfig(
        stiffness=(k, 1e3, 1e3),
        damping=(d, 0, 0),
        k_adm=(0, 0, 0),
        ff_margin=100.0,
        max_offset=0.02,
    )
    adm = Admittance(cfg, dt)
    zero = np.zeros(3)
    f_exp = np.array([-e, 0.0, 0.0])  # expected pull of e N, none measured: error +e
    cmd, ff = np.zeros(3), np.zeros(3)
    a = (d / dt) / (k + d / dt)
    for step in range(1, 501):
        adm.step(zero, zero, zero, f_exp, cmd, ff)
        expected = e / k * (1.0 - a**step)
        assert cmd[0] == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert cmd[1] == 0.0 and cmd[2] == 0.0
    assert cmd[0] == pytest.approx(e / k, rel=1e-6)  # settled at the static offset e / K
    assert ff[0] == pytest.approx(e)  # the feedforward realises the expected force


def test_lateral_damping_set_mid_run_is_the_law_with_that_damping() -> None:
    """From the step it is set, the offset follows eq. (4) with the new D across (x, y),
    from where it was; along z the configured D stays; a reset restores the paper's."""
    dt, e = 0.001, 0.6
    cfg = AdmittanceConfig(k_adm=(0, 0, 0), ff_margin=100.0)
    adm = Admittance(cfg, dt)
    zero, f_exp = np.zeros(3), np.array([-e, -e, -e])
    cmd, ff = np.zeros(3), np.zeros(3)
    for _ in range(50):
        adm.step(zero, zero, zero, f_exp, cmd, ff)
    before = cmd.copy()
    adm.set_lateral_damping(30.0)
    adm.step(zero, zero, zero, f_exp, cmd, ff)
    k = np.asarray(cfg.stiffness)
    d = np.array([30.0, 30.0, 200.0]) / dt
    assert cmd == pytest.approx((d * before + e) / (k + d), rel=1e-12)
    adm.reset()
    adm.step(zero, zero, zero, f_exp, cmd, ff)
    assert cmd[0] == pytest.approx(e / (k[0] + 5.0 / dt), rel=1e-12)


def test_position_term_and_weight_follow_eq3() -> None:
    """With R_c K_adm, a lag of the TCP behind the reference asks for more push."""
    cfg = AdmittanceConfig(stiffness=(100, 100, 100), damping=(0, 0, 0), k_adm=(50, 50, 50), rc=1)
    adm = Admittance(cfg, 0.001)
    cmd, ff = np.zeros(3), np.zeros(3)
    pos = np.array([0.0, 0.0, 0.002])  # 2 mm above the reference
    adm.step(np.zeros(3), pos, np.zeros(3), np.zeros(3), cmd, ff)
    # delta = -R_c K_adm (x - x_ref) / K = -50 * 0.002 / 100
    assert cmd[2] == pytest.approx(-0.001)


def test_feedforward_does_not_chase_a_contact_that_gave_way() -> None:
    cfg = AdmittanceConfig(ff_margin=0.3)
    adm = Admittance(cfg, 0.001)
    cmd, ff = np.zeros(3), np.zeros(3)
    adm.step(np.zeros(3), np.zeros(3), np.zeros(3), np.array([0, 0, 2.0]), cmd, ff)
    assert ff[2] == pytest.approx(-0.3)  # no resistance measured: push at most the margin
    adm.step(np.array([0, 0, 2.5]), np.zeros(3), np.zeros(3), np.array([0, 0, 2.0]), cmd, ff)
    assert ff[2] == pytest.approx(-2.0)  # resistance there: the full expected force


@pytest.mark.parametrize(
    "kwargs",
    [
        {"stiffness": (np.nan, 300.0, 600.0)},
        {"damping": (5.0, -1.0, 20.0)},
        {"k_adm": (1.0, 2.0)},
        {"rc": float("inf")},
        {"max_offset": 0.0},
    ],
)
def test_bad_admittance_parameters_are_refused(kwargs) -> None:
    with pytest.raises(InvalidParameter, match="must"):
        AdmittanceConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"window": -0.05}, r"window must be within \[0.001, 1\]"),
        ({"band_min": (0.1, 0.1, -1.0)}, "band_min"),
        ({"amplitude_limit": float("nan")}, "amplitude_limit"),
        ({"vibration_changes": 0}, "vibration_changes"),
    ],
)
def test_bad_evaluation_parameters_are_refused(kwargs, match) -> None:
    with pytest.raises(InvalidParameter, match=match):
        EvaluationConfig(**kwargs)


def test_evaluator_classifies_synthetic_swings_and_offsets() -> None:
    """A 1 Hz force swing through the band is vibration; a lasting offset is translation."""
    dt, cfg = 0.001, EvaluationConfig().resolved(CellGeometry().clearance)
    zero = np.zeros(3)
    for kind in ("vibration", "translation", "none"):
        ev = ForceStateEvaluator(cfg, dt)
        last = None
        for k in range(3000):
            t = k * dt
            fy = {
                "vibration": 0.5 * np.sin(2 * np.pi * t),
                "translation": 0.5 * (t > 0.5),
                "none": 0.05 * np.sin(2 * np.pi * 7 * t),
            }[kind]
            dev_y = {"vibration": 0.0008 * np.sin(2 * np.pi * t)}.get(kind, 0.0)
            ev.push(np.array([0.0, fy, 0.0]))
            if k % 10 == 9:
                last = ev.assess(t, zero, zero, np.array([0.0, dev_y, 0.0]))
        assert last is not None
        assert last.classification == kind
        if kind == "vibration":
            assert last.frequency[1] == pytest.approx(1.0, rel=0.1)
            assert last.amplitude[1] == pytest.approx(0.0008, rel=0.1)


@pytest.mark.parametrize("freq", [0.5, 2.0])
def test_each_confirmed_extreme_keeps_its_rise_from_the_crossing_before_it(freq) -> None:
    """A centred swing crosses the reference on its way back just as its extreme is
    confirmed (half the swing back): the extreme's rise is still timed from the
    crossing before it, a quarter period (it read about zero or below)."""
    dt, cfg = 0.001, EvaluationConfig().resolved(CellGeometry().clearance)
    ev = ForceStateEvaluator(cfg, dt)
    zero, rises, seen = np.zeros(3), [], 0.0
    for k in range(int(3.0 / freq / dt)):
        t = k * dt
        ev.push(np.array([0.0, 0.0, 1.0]))  # in contact: the tracker runs
        ev.fold(np.array([0.0, 0.001 * np.sin(2 * np.pi * freq * t), 0.0]), zero, t)
        if k % 10 == 9:
            ev.assess(t, zero, zero, zero)
            if ev.swing.n_confirmed[1] > seen:
                seen = ev.swing.n_confirmed[1]
                rises.append(float(ev.swing.rise[1, 0]))
    assert len(rises) >= 4
    assert np.allclose(rises, 0.25 / freq, atol=0.02), rises


def test_the_contact_fit_bounds_a_wall_dragged_swing_and_stops_at_the_latch() -> None:
    """Samples in wall contact (|F| above both bands' thresholds, its sign naming the
    wall) sit at the jack's position plus that wall's gap: the fit's lower bound comes
    within 0.1 mm of the amplitude (above it by at most the grid's 3 % step in
    frequency allows). After the latch (``reseat``) the fit is off, its
    arrays cleared where the control loop writes them."""
    dt, cfg = 0.001, EvaluationConfig().resolved(CellGeometry().clearance)
    ev = ForceStateEvaluator(cfg, dt)
    walls, zero = ev.fit.state.walls, np.zeros(3)
    amp, freq, gap = 1.2e-3, 3.0, 0.1e-3

    def feed(t0: float, seconds: float) -> list[tuple[float, float]]:
        lows = []
        for k in range(int(seconds / dt)):
            t = t0 + k * dt
            v = np.cos(2 * np.pi * freq * t)
            side = 1.0 if v > 0 else -1.0  # the trailing wall drags the plug along
            ev.push(np.array([0.0, 2.0 * side if abs(v) > 0.3 else 0.0, 1.0]))
            y = amp * np.sin(2 * np.pi * freq * t) - side * gap
            ev.fold(np.array([0.0, y, 0.0]), zero, t)
            if k % 10 == 9:
                ev.assess(t, zero, zero, zero)
                lows.append((float(ev.fit.out.amplitude_floor[1]), float(ev.fit.out.frequency[1])))
        return lows

    low, fitted = max(feed(0.0, 1.0))
    assert amp - 0.1e-3 < low <= amp + 0.01e-3, low
    assert fitted == pytest.approx(freq, rel=0.05)
    ev.reseat(zero)
    assert ev.fit.state.walls is walls and not walls.any()
    assert max(feed(1.0, 0.5)) == (0.0, 0.0)
