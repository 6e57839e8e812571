"""Sweep designs: enumeration, seeded draws, validation, case setup, and one case's row."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import Cell, InvalidParameter
from sim.experiments.sweep import MAX_CASES, SweepDesign, run_case
from sim.experiments.sweep_axes import AXES


def test_grid_enumerates_every_combination_row_major():
    d = SweepDesign.from_dict(
        {
            "grid": {
                "amplitude_mm": {"min": 0.5, "max": 2.0, "num": 4},
                "controller": ["admittance", "impedance"],
                "seed": [0, 3, 7],
            },
            "fixed": {"frequency_hz": 1.5},
        }
    )
    assert len(d) == 4 * 2 * 3
    cases = d.cases()
    assert [c.index for c in cases] == list(range(24))
    combos = {(c.params["amplitude_mm"], c.params["controller"], c.params["seed"]) for c in cases}
    assert len(combos) == 24
    assert cases[0].params == {
        "amplitude_mm": 0.5,
        "controller": "admittance",
        "seed": 0,
        "frequency_hz": 1.5,
    }
    assert cases[1].params["seed"] == 3 and cases[3].params["controller"] == "impedance"
    assert cases[6].params["amplitude_mm"] == pytest.approx(1.0)
    again = SweepDesign.from_dict(d.as_dict())
    assert again.cases() == cases


def test_random_cases_depend_on_seed_and_index_only():
    spec = {
        "random": {
            "amplitude_mm": {"min": 0.5, "max": 2.0},
            "frequency_hz": {"min": 0.2, "max": 5.0},
            "controller": ["admittance", "impedance"],
            "seed": {"min": 1, "max": 9},
        },
        "samples": 300,
        "seed": 11,
    }
    d = SweepDesign.from_dict(spec)
    cases = d.cases()
    assert [d.case(i) for i in (299, 5, 0)] == [cases[299], cases[5], cases[0]]
    assert d.cases([7, 3]) == [cases[7], cases[3]]
    amp = np.array([c.params["amplitude_mm"] for c in cases])
    freq = np.array([c.params["frequency_hz"] for c in cases])
    assert amp.min() >= 0.5 and amp.max() <= 2.0 and freq.min() >= 0.2 and freq.max() <= 5.0
    assert {c.params["controller"] for c in cases} == {"admittance", "impedance"}
    assert {c.params["seed"] for c in cases} <= set(range(1, 10))
    other = SweepDesign.from_dict({**spec, "seed": 12}).cases()
    assert [c.params for c in other] != [c.params for c in cases]
    assert SweepDesign.from_dict(d.as_dict()).cases() == cases


@pytest.mark.parametrize(
    ("design", "says"),
    [
        ({}, "exactly one of"),
        ({"grid": {}}, "at least one axis"),
        ({"grid": {"jack_angle": [1]}}, "unknown axis 'jack_angle'; allowed axes: amplitude_mm"),
        ({"grid": {"amplitude_mm": [0.5, 7.0]}}, "amplitude_mm must be in (0, 5] mm, got 7.0"),
        ({"grid": {"frequency_hz": [0.0]}}, "frequency_hz must be in (0, 5] Hz"),
        ({"grid": {"force_limit_n": {"min": 0.5, "max": 30, "num": 3}}}, "in [1, 200] N"),
        ({"grid": {"amplitude_band_mm": [0.2, 3]}}, "amplitude_band_mm must be in [0, 2] mm"),
        ({"grid": {"controller": ["pid"]}}, "one of ['admittance', 'impedance']"),
        ({"grid": {"seed": [1.5]}}, "an integer in [0, 2147483647]"),
        ({"random": {"amplitude_mm": {"min": 0.5, "max": 2}}, "samples": 0}, "samples in [1,"),
        ({"random": {"amplitude_mm": {"min": 0.5, "max": 2}}, "samples": MAX_CASES + 1}, ""),
        (
            {
                "grid": {
                    "amplitude_mm": {"min": 0.1, "max": 5, "num": 400},
                    "frequency_hz": {"min": 0.1, "max": 5, "num": 400},
                }
            },
            "160000 cases; allowed: 1 to 100000",
        ),
        ({"grid": {"amplitude_mm": [1.0], "shift_mm": [2.0]}}, "not both"),
        ({"grid": {"rc": [1.0]}, "fixed": {"rc": 0.5}}, "both swept and fixed"),
        ({"grid": {"rc": [1.0]}, "start_s": -1}, "start_s must be within [0, 60]"),
        ({"grid": {"rc": [1.0]}, "speed": 2}, "unknown design fields ['speed']"),
    ],
)
def test_bad_designs_say_what_is_allowed(design, says):
    with pytest.raises(InvalidParameter) as err:
        SweepDesign.from_dict(design)
    assert says in str(err.value)


def test_case_setup_applies_each_axis():
    d = SweepDesign.from_dict(
        {
            "grid": {"amplitude_mm": [1.5], "seed": [0, 1, 2]},
            "fixed": {
                "controller": "impedance",
                "k_adm_n_per_m": 250.0,
                "rc_vibration": 0.7,
                "force_limit_n": 30.0,
                "amplitude_limit_mm": 1.5,
                "amplitude_band_mm": 0.4,
            },
            "seed": 4,
        }
    )
    onsets = []
    for case in d.cases():
        dist, config, hooks = case.setup()
        assert dist.kind == "vibration" and dist.amplitude == pytest.approx(1.5e-3)
        assert dist.frequency == 1.0  # the default when only the amplitude is swept
        assert not config.use_admittance
        assert config.admittance.k_adm == (250.0, 250.0, 250.0)
        assert config.admittance.rc_vibration == 0.7
        assert config.evaluation.force_limit == 30.0
        assert config.evaluation.amplitude_limit == pytest.approx(1.5e-3)
        assert config.evaluation.amplitude_threshold == pytest.approx(1.7e-3)
        assert hooks == []
        onsets.append(dist.onset)
    assert onsets[0] == 0.0  # seed 0 is the nominal case
    assert all(0.0 < o < 1.0 for o in onsets[1:]) and onsets[1] != onsets[2]
    assert d.case(2).setup()[0].onset == onsets[2]  # seeded: the same every time
    shift = SweepDesign.from_dict({"grid": {"shift_mm": [-2.0]}}).case(0).setup()[0]
    assert shift.kind == "shift" and shift.shift == pytest.approx(-2e-3) and shift.onset == 0.0


def test_every_axis_is_in_the_registry_with_its_limits():
    for name, axis in AXES.items():
        assert name == axis.name and axis.description
        if axis.kind == "choice":
            assert axis.choices
        else:
            assert math.isfinite(axis.low) and axis.high > axis.low


def test_a_case_gives_the_same_row_in_a_reused_and_a_fresh_cell(reference):
    d = SweepDesign.from_dict(
        {"grid": {"amplitude_mm": [2.0], "frequency_hz": [1.5, 0.5]}, "start_s": 5.0}
    )
    reused = Cell()
    first = run_case(reused, reference, d.case(0))
    second = run_case(reused, reference, d.case(1))
    assert run_case(Cell(), reference, d.case(1)) == second
    for row in (first, second):
        assert row["outcome"] in ("success", "stopped", "failed") and row["error"] is None
        assert len(row["mean_abs_force_n"]) == 3 and row["peak_force_n"] > 0
        assert row["duration_s"] > 0 and row["classification"] in ("none", "vibration")
    assert first["stop_s"] is not None and "vibration amplitude" in first["stop_reason"]
