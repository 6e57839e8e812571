"""SMMD-DTW recovers known time warps, with far fewer DP cells than whole DTW."""

from __future__ import annotations

import numpy as np
import pytest

from learning import (
    Alignment,
    ChannelScaler,
    Segmentation,
    align,
    segment_phases,
    warp_to_reference,
)
from learning.errors import InvalidConfig
from tests.learning.synthetic import Warped, warped_demos

Data = tuple[Warped, list[np.ndarray], Segmentation]


def _time_error(warped: Warped, al: Alignment) -> float:
    """Mean |recovered - true| demo time over the reference's samples [fraction of duration]."""
    ref = al.reference
    n_ref = warped.demos[ref].samples
    errors = []
    for d, demo in enumerate(warped.demos):
        if d == ref:
            continue
        # true: the demo time whose base time equals the reference sample's base time
        true_t = np.interp(warped.base_time[ref], warped.base_time[d], demo.t)
        got_t = warp_to_reference(al.paths[d], demo.t, n_ref)
        errors.append(np.mean(np.abs(got_t - true_t)) / demo.duration)
    return float(np.mean(errors))


@pytest.fixture(scope="module")
def demos() -> Data:
    w = warped_demos(count=6, samples=1500, seed=4)
    raw = [d.signals() for d in w.demos]
    scaler = ChannelScaler.fit(raw)
    z = [scaler.transform(s) for s in raw]
    seg = segment_phases([d.t for d in w.demos], z, phases=10, seed=0)
    return w, z, seg


def test_smmd_recovers_known_warps(demos: Data) -> None:
    w, z, seg = demos
    al = align(z, seg.bounds)
    assert _time_error(w, al) < 0.02
    for d, path in enumerate(al.paths):
        assert tuple(path[0]) == (0, 0)
        assert tuple(path[-1]) == (len(z[al.reference]) - 1, len(z[d]) - 1)
        assert np.all(np.diff(path, axis=0) >= 0)
    # medoid: smallest row sum of the pair distances
    assert al.pair_distances is not None
    assert al.reference == int(np.argmin(al.pair_distances.sum(axis=1)))


def test_smmd_fills_at_least_5x_fewer_cells(demos: Data) -> None:
    w, z, seg = demos
    smmd = align(z, seg.bounds, reference=0)
    whole = align(z, None, reference=0)
    assert whole.cells == sum(len(z[0]) * len(s) for s in z[1:])
    assert whole.cells >= 5 * smmd.cells
    assert _time_error(w, whole) < 0.02
    # the phase-wise optimum is constrained, so never better than the global one
    assert np.all(smmd.distances >= whole.distances - 1e-9)


def test_caller_chosen_reference_and_threads(demos: Data) -> None:
    _, z, seg = demos
    one = align(z, seg.bounds, reference=2, workers=1)
    many = align(z, seg.bounds, reference=2, workers=4)
    assert one.reference == 2 and one.pair_distances is None
    np.testing.assert_allclose(one.distances, many.distances, rtol=1e-12)
    for p, q in zip(one.paths, many.paths, strict=True):
        np.testing.assert_array_equal(p, q)
    with pytest.raises(InvalidConfig, match="reference"):
        align(z, seg.bounds, reference=len(z))


def test_progress_reaches_one(demos: Data) -> None:
    _, z, seg = demos
    seen: list[float] = []
    align(z[:3], seg.bounds[:3], progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) == 3 + 2
