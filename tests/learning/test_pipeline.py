"""End to end on insertion-like demonstrations, and clear errors for bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from learning import (
    InvalidConfig,
    InvalidDemonstration,
    LearnConfig,
    LearnedModel,
    NotEnoughDemonstrations,
    NotEnoughSamples,
    Trajectory,
    learn,
)
from tests.learning.synthetic import DEPTH, JACK, Demo, insertion_demos

STAGES = ["segmentation", "dtw", "gmm", "gmr"]
Learned = tuple[list[Demo], LearnedModel, list[tuple[str, float]]]


@pytest.fixture(scope="module")
def learned() -> Learned:
    demos = insertion_demos(6, seed=3, rates=(100.0, 200.0, 50.0))
    calls: list[tuple[str, float]] = []
    model = learn(demos, config=LearnConfig(), progress=lambda s, f: calls.append((s, f)))
    return demos, model, calls


def test_reference_goes_from_above_the_jack_to_full_depth(learned: Learned) -> None:
    _, model, _ = learned
    assert model.t[0] == 0.0 and np.allclose(np.diff(model.t), 1e-3)  # 1000 Hz
    assert model.position[0, 2] > JACK[2] + 0.02, "starts above the jack"
    bottom = JACK - np.array([0, 0, DEPTH])
    np.testing.assert_allclose(model.position[-1], bottom, atol=1.5e-3)
    assert model.force[:, 2].max() > 5.0, "expected force shows the insertion peak"
    assert np.all(np.isfinite(model.position_cov)) and np.all(np.isfinite(model.force_cov))


def test_reference_stays_inside_the_demos_envelope(learned: Learned) -> None:
    _, model, _ = learned
    pred = model.predict(model.aligned_t)
    # a smooth regression may cut a corner of the pointwise min/max by a hair
    lo = model.aligned_position.min(axis=0) - 2e-3
    hi = model.aligned_position.max(axis=0) + 2e-3
    assert np.all((pred.position >= lo) & (pred.position <= hi))


def test_reference_is_smoother_than_every_demo(learned: Learned) -> None:
    _, model, _ = learned
    q = model.quality
    assert q["reference_smoother_than_all"]
    assert q["rms_jerk_reference"] < 0.2 * min(q["rms_jerk_demos"])


def test_covariance_narrows_near_the_jack(learned: Learned) -> None:
    _, model, _ = learned
    spread = np.trace(model.position_cov, axis1=1, axis2=2)
    near = np.linalg.norm(model.position - JACK, axis=1) < 0.02
    assert near.sum() > 100
    assert spread[near].max() < 0.05 * spread[0]


def test_report_progress_and_shapes(learned: Learned) -> None:
    demos, model, calls = learned
    assert {s for s, _ in calls} == set(STAGES)
    order = [STAGES.index(s) for s, _ in calls]
    assert order == sorted(order) and all(0.0 <= f <= 1.0 for _, f in calls)
    for stage in STAGES:
        assert [f for s, f in calls if s == stage][-1] == 1.0
    D, K = len(demos), model.config.clusters
    n_ref = len(demos[model.reference].t)
    assert model.aligned_position.shape == model.aligned_force.shape == (D, n_ref, 3)
    assert model.phase_bounds.shape == model.phase_times.shape == (D, K + 1)
    assert model.gmm.means.shape == (12, 7) and model.gmm.covariances.shape == (12, 7, 7)
    q = model.quality
    assert len(q["phase_durations_s"]) == D and len(q["outliers"]) == D
    assert q["dp_cells"] * 5 < q["dp_cells_whole_sequence"]
    assert set(model.timings) == set(STAGES)


def test_round_trip_through_arrays(learned: Learned) -> None:
    _, model, _ = learned
    back = LearnedModel.from_arrays(model.to_arrays(), model.metadata())
    arrays = back.to_arrays()
    assert arrays.keys() == model.to_arrays().keys()
    for k, v in model.to_arrays().items():
        np.testing.assert_array_equal(arrays[k], v)
    assert back.config == model.config and back.quality == model.quality
    pred = back.predict(model.t[::97])
    np.testing.assert_allclose(pred.position, model.position[::97], rtol=0, atol=1e-12)
    np.testing.assert_allclose(pred.force_cov, model.force_cov[::97], rtol=0, atol=1e-12)


def test_accepts_sim_demonstrations_and_different_rates() -> None:
    sim_demo = pytest.importorskip("sim.teaching.demonstration")
    out = []
    for d in insertion_demos(3, seed=5, rates=(50.0, 400.0, 125.0)):
        n = len(d.t)
        out.append(
            sim_demo.Demonstration(
                t=d.t, position=d.position, orientation=np.tile([1.0, 0, 0, 0], (n, 1)),
                force=d.force, torque=np.zeros((n, 3)), handle=d.position,
                fixture=np.zeros(n), depth=np.zeros(n), latch=np.zeros(n), rate=100.0,
            )
        )  # fmt: skip
    model = learn(out, config=LearnConfig(components=6))
    assert model.orientation is not None and model.torque is not None
    np.testing.assert_allclose(model.orientation, np.tile([1.0, 0, 0, 0], (len(model.t), 1)))
    assert np.all(np.isfinite(model.position))


def _demo(n: int = 60, **over: np.ndarray) -> Trajectory:
    t = np.linspace(0, 1, n)
    base = {"t": t, "position": np.column_stack([t, t**2, 1 - t]), "force": np.zeros((n, 3))}
    base.update(over)
    return Demo(**base)  # type: ignore[return-value]


def test_bad_input_gets_a_clear_error() -> None:
    good = _demo()
    with pytest.raises(NotEnoughDemonstrations, match="at least 2"):
        learn([good])
    nan_pos = good.position.copy()
    nan_pos[7, 1] = np.nan
    with pytest.raises(InvalidDemonstration, match=r"demonstration 1: position .*NaN"):
        learn([good, replace(good, position=nan_pos)])
    with pytest.raises(InvalidDemonstration, match="force .*inf"):
        learn([good, replace(good, force=np.full((60, 3), np.inf))])
    with pytest.raises(InvalidDemonstration, match="3 channels, got 2"):
        learn([good, replace(good, position=good.position[:, :2])])
    t_bad = good.t.copy()
    t_bad[10] = t_bad[9]
    with pytest.raises(InvalidDemonstration, match="strictly increasing"):
        learn([good, replace(good, t=t_bad)])
    with pytest.raises(InvalidDemonstration, match="samples but t has"):
        learn([good, replace(good, force=np.zeros((59, 3)))])
    with pytest.raises(InvalidDemonstration, match="has no t, position, force"):
        learn([good, object()])
    with pytest.raises(NotEnoughSamples, match="fewer than the 10 phases"):
        learn([good, _demo(n=8)])
    with pytest.raises(NotEnoughSamples, match="50-component GMM"):
        learn([_demo(15), _demo(15)], config=LearnConfig(clusters=3, components=50))
    with pytest.raises(InvalidConfig, match="reference must be an index in 0..1"):
        learn([good, good], config=LearnConfig(reference=2))


@pytest.mark.parametrize(
    "kwargs",
    [{"clusters": 0}, {"components": 1.5}, {"control_rate": -1.0}, {"band": -3},
     {"reg_covar": float("nan")}, {"method": "fast"}, {"reference": -1}],
)  # fmt: skip
def test_bad_config_is_rejected(kwargs: dict[str, object]) -> None:
    with pytest.raises(InvalidConfig, match=next(iter(kwargs))):
        LearnConfig(**kwargs)  # type: ignore[arg-type]


def test_degenerate_demos_give_finite_results() -> None:
    """Motionless, force-free demonstrations: nothing to learn, but never NaN."""
    still = [_demo(80, position=np.zeros((80, 3))), _demo(90, position=np.zeros((90, 3)))]
    model = learn(still, config=LearnConfig(components=3))
    for arr in model.to_arrays().values():
        assert np.all(np.isfinite(arr))
    assert np.allclose(model.position, 0.0, atol=1e-9)


def test_path_initialised_gmm_follows_the_demos(learned: Learned) -> None:
    """gmm_init="path" spends components where the hand moves: a closer reference."""
    demos, path, _ = learned
    model = learn(demos, config=LearnConfig(gmm_init="kmeans"))

    def excursion(m: LearnedModel) -> float:
        pred = m.predict(m.aligned_t).position
        lo, hi = m.aligned_position.min(axis=0), m.aligned_position.max(axis=0)
        return float(np.max(np.maximum(lo - pred, pred - hi)))

    assert excursion(path) <= excursion(model) + 1e-4
    assert path.quality["reference_smoother_than_all"]
    with pytest.raises(InvalidConfig, match="gmm_init"):
        LearnConfig(gmm_init="random")  # type: ignore[arg-type]
