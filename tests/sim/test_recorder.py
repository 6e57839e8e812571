"""Recorder: sampling rate, fidelity to the cell's state, streaming, interruption, bad input."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sim import Cell, Demonstration, InvalidParameter, RecorderError
from sim.teaching.demonstration import ARRAY_FIELDS
from sim.teaching.demonstrator import ScriptedDemonstrator
from sim.teaching.haptic import HapticMapping
from sim.teaching.recorder import Recorder, RecorderConfig


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


def _press_in(cell: Cell, recorder: Recorder, *, chunk: int = 3) -> None:
    """Move above the mouth and press the plug in, stepping through the recorder."""
    home, mouth = cell.target, cell.mouth_position()
    above = mouth + [0.0, 0.0, 0.004]
    for s in np.linspace(0.0, 1.0, 400):
        cell.set_target(home + (0.5 - 0.5 * np.cos(np.pi * s)) * (above - home))
        recorder.advance(chunk)
    recorder.advance(500)
    for z in np.linspace(0.004, -0.018, 1800):
        cell.set_target(mouth + [0.0, 0.0, z])
        recorder.advance(chunk)
    recorder.advance(300)


@pytest.mark.parametrize("rate", [50.0, 100.0, 250.0, 1000.0])
def test_rates_dividing_the_physics_rate_are_exact(cell: Cell, rate: float) -> None:
    cell.reset()
    rec = Recorder(cell, RecorderConfig(rate=rate))
    rec.start()
    for n in (1, 7, 3, 989):  # any run lengths: the schedule is the cell's clock
        rec.advance(n)
    demo = rec.stop()
    assert demo.samples == round(rate) + 1 and demo.rate == rate
    np.testing.assert_allclose(np.diff(demo.t), 1.0 / rate, atol=1e-9)
    assert demo.t[0] == 0.0


def test_other_rates_are_exact_on_average_and_increasing(cell: Cell) -> None:
    cell.reset()
    rec = Recorder(cell, RecorderConfig(rate=60.0))
    rec.start()
    rec.advance(3000)
    demo = rec.stop()
    achieved = (demo.samples - 1) / demo.duration
    assert abs(achieved - 60.0) / 60.0 < 0.01
    assert np.all(np.diff(demo.t) > 0)
    assert np.all(np.abs(demo.t - np.arange(demo.samples) / 60.0) <= 0.0005 + 1e-9)


def test_recorded_samples_equal_the_cell_state_and_stream_in_chunks(cell: Cell) -> None:
    cell.reset()
    chunks: list[dict[str, np.ndarray]] = []
    rec = Recorder(cell, RecorderConfig(rate=100.0, chunk_seconds=0.5), on_chunk=chunks.append)
    rec.start(source="rest", meta={"operator": "test"})
    _press_in(cell, rec)
    state = cell.state()
    mid = rec.partial()
    demo = rec.stop()
    assert not mid.complete and mid.samples == demo.samples and not rec.recording
    assert demo.success and demo.complete and demo.source == "rest"
    assert demo.meta["operator"] == "test"
    last = {
        "position": state.tcp_position,
        "orientation": state.tcp_quat,
        "force": state.force,
        "torque": state.torque,
        "handle": state.target,
    }
    for name, value in last.items():
        np.testing.assert_allclose(getattr(demo, name)[-1], value, atol=1e-12, err_msg=name)
    assert demo.depth[-1] == pytest.approx(state.depth, abs=1e-12)
    assert demo.latch[-1] == 1.0 and demo.fixture[-1] == pytest.approx(state.fixture_offset)
    assert demo.t[-1] == pytest.approx(state.time - demo.meta["start_time"], abs=1e-9)
    # The chunks are every 50 samples and concatenate to the demonstration exactly.
    assert all(len(c["t"]) == 50 for c in chunks[:-1]) and 0 < len(chunks[-1]["t"]) <= 50
    for name in ARRAY_FIELDS:
        np.testing.assert_array_equal(
            np.concatenate([c[name] for c in chunks]), getattr(demo, name), err_msg=name
        )
    for name, arr in demo.arrays().items():
        assert np.all(np.isfinite(arr)), name
    # Quaternions keep one sign (no flips between neighbours).
    assert np.all(np.sum(demo.orientation[1:] * demo.orientation[:-1], axis=1) > 0.99)


def test_a_failing_stream_callback_loses_nothing(cell: Cell) -> None:
    cell.reset()
    got: list[dict[str, np.ndarray]] = []
    fail = {"on": True}

    def sink(arrays: dict[str, np.ndarray]) -> None:
        if fail["on"]:
            raise OSError("disk full")
        got.append(arrays)

    rec = Recorder(cell, RecorderConfig(rate=100.0, chunk_seconds=0.1), on_chunk=sink)
    rec.start()
    with pytest.raises(OSError, match="disk full"):
        rec.advance(200)
    assert rec.recording
    fail["on"] = False
    rec.advance(200)
    demo = rec.stop()
    np.testing.assert_array_equal(np.concatenate([c["t"] for c in got]), demo.t)


def test_interrupted_demonstration_is_kept_and_marked_incomplete(cell: Cell, tmp_path) -> None:
    cell.reset()
    haptic = HapticMapping(cell)
    rec = Recorder(cell, haptic=haptic)
    demonstrator = ScriptedDemonstrator(haptic, seed=11)
    rec.start(source="scripted", seed=11)
    for n in itertools.islice(demonstrator.updates(), 1000):  # 4 s of a ~9 s demonstration
        rec.advance(n)
    demo = rec.stop()
    assert not demo.success and not demo.complete
    assert demo.samples == 401 and demo.duration == pytest.approx(4.0)
    demo.save(tmp_path / "cut.npz")
    back = Demonstration.load(tmp_path / "cut.npz")
    assert not back.complete and back.samples == demo.samples and back.seed == 11


def test_bad_use_gives_clear_errors_and_the_recorder_stays_usable(cell: Cell) -> None:
    cell.reset()
    rec = Recorder(cell)
    with pytest.raises(RecorderError, match="not recording"):
        rec.stop()
    with pytest.raises(RecorderError, match="not recording"):
        rec.partial()
    for bad in (49.0, 1001.0, float("nan"), "fast", 0.0):
        with pytest.raises(InvalidParameter, match=r"\[50, 1000\] Hz|number"):
            rec.start(rate=bad)  # type: ignore[arg-type]
        assert not rec.recording
    with pytest.raises(InvalidParameter, match="rate"):
        RecorderConfig(rate=2000.0)
    with pytest.raises(InvalidParameter, match="chunk_seconds"):
        RecorderConfig(chunk_seconds=0.0)
    rec.start()
    with pytest.raises(RecorderError, match="too short|at least 2"):
        rec.stop()  # one sample only
    assert not rec.recording
    rec.start(rate=200.0)
    with pytest.raises(RecorderError, match="already recording"):
        rec.start()
    rec.advance(100)  # the first recording went on
    demo = rec.stop()
    assert demo.samples == 21 and demo.rate == 200.0


def test_a_reset_during_recording_is_refused_and_the_samples_kept(cell: Cell) -> None:
    cell.reset()
    rec = Recorder(cell)
    rec.start()
    rec.advance(1000)
    cell.reset()
    with pytest.raises(RecorderError, match="reset"):
        rec.advance(10)
    demo = rec.stop()
    assert demo.samples == 101 and not demo.complete


def test_recording_does_not_change_the_physics(cell: Cell) -> None:
    finals = []
    for record in (False, True):
        cell.reset()
        haptic = HapticMapping(cell)
        rec = Recorder(cell, haptic=haptic)
        if record:
            rec.start()
        for n in itertools.islice(ScriptedDemonstrator(haptic, seed=5).updates(), 600):
            rec.advance(n)
        finals.append(cell.state())
    assert finals[0].time == finals[1].time
    np.testing.assert_array_equal(finals[0].q, finals[1].q)
