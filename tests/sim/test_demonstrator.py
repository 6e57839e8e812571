"""Scripted demonstrations: success, variety, tremor, recorded signals, determinism, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import savgol_filter, welch

from sim import Cell, Demonstration, InvalidParameter
from sim.teaching.demonstrator import DemonstratorConfig, synthesize, synthesize_many
from tests.support import run_main

SEEDS = range(6)


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


@pytest.fixture(scope="module")
def demos(cell: Cell) -> list[Demonstration]:
    """The six default demonstrations (seeds 0-5), synthesised once for this module."""
    return synthesize_many(len(SEEDS), seed=0, rate=100.0, cell=cell)


def _free(demo: Demonstration, cell: Cell) -> np.ndarray:
    """Mask of free-motion samples: outside the jack and > 2 mm above the mouth."""
    return (demo.depth == 0.0) & (demo.position[:, 2] > cell.mouth_home[2] + 0.002)


def _approach(demo: Demonstration, cell: Cell, n: int = 200) -> np.ndarray:
    """The first free-motion stretch (home to the mouth) resampled to ``n`` points (n, 3)."""
    idx = np.flatnonzero(_free(demo, cell))
    breaks = np.flatnonzero(np.diff(idx) > 1)
    seg = demo.position[idx[0] : (idx[breaks[0]] if breaks.size else idx[-1]) + 1]
    u, s = np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, len(seg))
    return np.stack([np.interp(u, s, seg[:, j]) for j in range(3)], axis=1)


def test_all_six_succeed_from_home_to_inserted(demos: list[Demonstration], cell: Cell) -> None:
    for demo, seed in zip(demos, SEEDS, strict=True):
        assert demo.success and demo.complete, seed
        assert demo.seed == seed and demo.source == "scripted"
        assert demo.depth[-1] >= cell.geometry.depth - 0.001 and demo.latch[-1] == 1.0
        assert np.linalg.norm(demo.position[0] - cell.home_position) < 1e-3
        assert demo.meta["retries"] == 0


def test_durations_spread_at_least_20_percent(demos: list[Demonstration]) -> None:
    durations = np.array([d.duration for d in demos])
    assert np.all((5.0 < durations) & (durations < 14.0)), durations
    spread = (durations.max() - durations.min()) / durations.mean()  # (max - min) / mean
    assert spread >= 0.2, durations


def test_free_motion_paths_differ_by_at_least_1_mm(demos: list[Demonstration], cell: Cell) -> None:
    paths = [_approach(d, cell) for d in demos]
    for i in range(len(paths)):
        for j in range(i + 1, len(paths)):
            rms = np.sqrt(np.mean(np.sum((paths[i] - paths[j]) ** 2, axis=1)))
            assert rms >= 1e-3, (i, j, rms)


def test_tremor_shows_in_the_spectrum_of_free_motion(
    demos: list[Demonstration], cell: Cell
) -> None:
    """Power at 8-12 Hz of the detrended TCP position exceeds 13-20 Hz and 4-7 Hz."""
    for demo in demos:
        pos = demo.position[_free(demo, cell)]
        detrended = pos - savgol_filter(pos, 31, 3, axis=0)  # removes the slow motion
        freqs, psd = welch(detrended, fs=demo.rate, nperseg=128, axis=0)
        power = psd.sum(axis=1)

        def band(lo: float, hi: float, f: np.ndarray = freqs, p: np.ndarray = power) -> float:
            return float(p[(f >= lo) & (f <= hi)].mean())

        assert band(8, 12) > 10 * band(13, 20), demo.seed
        assert band(8, 12) > 2 * band(4, 7), demo.seed


def test_recorded_signals(demos: list[Demonstration], cell: Cell) -> None:
    for demo in demos:
        for name, arr in demo.arrays().items():
            assert np.all(np.isfinite(arr)), name
        assert np.all(np.diff(demo.t) > 0)
        achieved = (demo.samples - 1) / demo.duration
        assert abs(achieved - demo.rate) / demo.rate < 0.01
        force = np.linalg.norm(demo.force, axis=1)
        assert force[_free(demo, cell)].max() < 0.5
        peak = int(np.argmax(force))
        # The peak is in contact: at the mouth's chamfer, in the jack or at the floor.
        assert demo.position[peak, 2] < cell.mouth_home[2] + cell.geometry.chamfer
        assert 2.0 < force[peak] < 20.0
        # The haptic target leads the TCP (by ~v D / K in free motion: about 1 cm at the
        # quickest approach) and ends pressed a few mm below the seated plug.
        lag = np.linalg.norm(demo.handle - demo.position, axis=1)
        assert lag[_free(demo, cell)].max() < 0.015
        assert 0.001 < demo.position[-1, 2] - demo.handle[-1, 2] < 0.0035


def test_clutching_switches_to_the_fine_scale(demos: list[Demonstration]) -> None:
    clutched = [d for d in demos if d.meta["plan"]["clutch"]]
    assert 0 < len(clutched) < len(demos)
    for d in clutched:
        assert d.scale == pytest.approx(d.meta["plan"]["fine_scale"])
        assert d.scale < d.meta["plan"]["coarse_scale"]


def test_same_seed_same_demonstration(demos: list[Demonstration], cell: Cell) -> None:
    again = synthesize(cell, 2, rate=100.0)
    for name, arr in demos[2].arrays().items():
        np.testing.assert_array_equal(getattr(again, name), arr, err_msg=name)
    assert again.metadata() == demos[2].metadata()
    other = synthesize(Cell(), 2, rate=50.0)  # a fresh cell, another rate: same motion
    np.testing.assert_allclose(other.position, demos[2].position[::2], atol=1e-9)


def test_bad_parameters_are_refused(cell: Cell) -> None:
    with pytest.raises(InvalidParameter, match="rate"):
        synthesize(cell, 0, rate=20.0)
    with pytest.raises(InvalidParameter, match="count"):
        synthesize_many(0)
    with pytest.raises(InvalidParameter, match="lo <= hi"):
        DemonstratorConfig(tempo=(1.5, 1.0))
    with pytest.raises(InvalidParameter, match="update_period"):
        DemonstratorConfig(update_period=0.5)


def test_cli_demo_synth_writes_files_and_json(tmp_path: Path) -> None:
    out = tmp_path / "demos"
    ran = run_main("demo", "synth", "--count", "2", "--seed", "0", "--out", str(out), "--json")
    assert ran.returncode == 0, ran.stderr
    report = json.loads(ran.stdout)
    assert report["count"] == 2 and report["all_success"]
    rows = report["demonstrations"]
    assert [r["file"] for r in rows] == ["demo_000.npz", "demo_001.npz"]
    index = json.loads((out / "index.json").read_text())
    for row, entry in zip(rows, index["demonstrations"], strict=True):
        assert {"duration_s", "samples", "success", "peak_force_n", "file", "seed"} <= set(row)
        demo = Demonstration.load(out / row["file"])
        assert demo.samples == row["samples"] == entry["samples"]
        assert demo.success and row["success"] and demo.seed == row["seed"]
        assert row["duration_s"] == pytest.approx(demo.duration, abs=1e-3)
        assert row["peak_force_n"] == pytest.approx(demo.peak_force, abs=1e-3)
    code, _, err = run_main("demo", "synth", "--count", "101", "--out", str(out))
    assert code == 2 and "--count must be within [1, 100]" in err
    code, _, err = run_main("demo", "synth", "--rate", "5000", "--out", str(out))
    assert code == 2 and "[50, 1000] Hz" in err
