"""K-means phases: the same ordered, contiguous, non-empty phases in every demo."""

from __future__ import annotations

import numpy as np
import pytest

from learning import ChannelScaler, NotEnoughSamples, segment_phases
from learning.errors import InvalidConfig
from learning.segment import _monotone_labels
from tests.learning.synthetic import insertion_demos, warped_demos


def test_phases_are_contiguous_ordered_and_non_empty() -> None:
    demos = insertion_demos(5, seed=1, rates=(100.0, 250.0))
    raw = [np.hstack([d.position, d.force]) for d in demos]
    scaler = ChannelScaler.fit(raw)
    seg = segment_phases([d.t for d in demos], [scaler.transform(r) for r in raw], phases=10)
    assert seg.phases == 10 and seg.durations.shape == (5, 10)
    for d, b in zip(demos, seg.bounds, strict=True):
        assert b[0] == 0 and b[-1] == len(d.t)
        assert np.all(np.diff(b) >= 1), "every phase non-empty"
    np.testing.assert_allclose(seg.durations.sum(axis=1), [d.t[-1] - d.t[0] for d in demos])
    assert np.all(seg.durations >= 0) and 0 <= seg.relabelled < 0.1


def test_phases_follow_a_known_warp() -> None:
    """Phase boundaries land at about the same base time in every warped demo."""
    w = warped_demos(count=4, samples=800, seed=2, noise=0.005)
    raw = [d.signals() for d in w.demos]
    scaler = ChannelScaler.fit(raw)
    seg = segment_phases([d.t for d in w.demos], [scaler.transform(r) for r in raw], phases=6)
    base = np.array([u[b[1:-1]] for u, b in zip(w.base_time, seg.bounds, strict=True)])
    assert np.max(base.std(axis=0)) < 0.02


def test_monotone_relabelling_removes_flicker() -> None:
    labels = np.array([0, 0, 1, 0, 0, 0, 1, 1, 1, 3, 1, 1, 2, 2, 2, 2, 0, 2, 3, 3, 3])
    out = _monotone_labels(labels, 4)
    want = [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 3, 3, 3]
    np.testing.assert_array_equal(out, want)  # only the flickers (2, 9, 16) change
    # a phase missing from the labels still gets at least one sample
    out = _monotone_labels(np.array([0, 0, 0, 2, 2, 2]), 3)
    assert list(out) == sorted(out) and set(out) == {0, 1, 2}


def test_too_short_demo_and_bad_config() -> None:
    t = [np.linspace(0, 1, 50), np.linspace(0, 1, 7)]
    z = [np.zeros((50, 6)), np.zeros((7, 6))]
    with pytest.raises(NotEnoughSamples, match="demonstration 1 has 7 samples"):
        segment_phases(t, z, phases=10)
    with pytest.raises(InvalidConfig, match="phases"):
        segment_phases(t, z, phases=0)
