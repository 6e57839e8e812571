"""Multi-dimensional DTW: invariants and agreement with dtaidistance."""

from __future__ import annotations

import numpy as np
import pytest

from learning import InvalidConfig, InvalidDemonstration, band_limits, dtw_distance, dtw_path

dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")


def _check_path(path: np.ndarray, n: int, m: int) -> None:
    assert path.dtype == np.int64 and path.shape[1] == 2
    assert tuple(path[0]) == (0, 0)
    assert tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert np.all((steps >= 0) & (steps <= 1)), "steps must be (1,1), (1,0) or (0,1)"
    assert np.all(steps.sum(axis=1) >= 1)


def test_identical_inputs_have_zero_distance() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 64, 301):
        a = rng.normal(size=(n, 6))
        res = dtw_path(a, a)
        assert res.distance == 0.0
        assert dtw_distance(a, a) == 0.0
        np.testing.assert_array_equal(res.path, np.column_stack([np.arange(n), np.arange(n)]))


@pytest.mark.parametrize("band", [None, 0, 3, 40])
def test_path_is_monotone_with_fixed_endpoints(band: int | None) -> None:
    rng = np.random.default_rng(1)
    for n, m in ((1, 1), (1, 9), (9, 1), (5, 17), (33, 20), (130, 127)):
        res = dtw_path(rng.normal(size=(n, 3)), rng.normal(size=(m, 3)), band=band)
        _check_path(res.path, n, m)
        lo, hi = band_limits(n, m, band)
        assert res.cells == int(np.sum(hi - lo))
        i, j = res.path.T
        assert np.all((j >= lo[i]) & (j < hi[i])), "path leaves the band"


@pytest.mark.parametrize("band", [None, 0, 2, 9, 50])
def test_matches_dtaidistance(band: int | None) -> None:
    """Distance and path equal dtaidistance's dtw_ndim on random floats (no ties)."""
    rng = np.random.default_rng(2)
    window = None if band is None else band + 1  # dtaidistance counts the diagonal
    for n, m, d in ((2, 2, 2), (5, 9, 3), (17, 16, 6), (40, 31, 4), (101, 130, 6), (257, 250, 7)):
        a, b = rng.normal(size=(n, d)), rng.normal(size=(m, d))
        ref_path, _ = dtw_ndim.warping_path(a, b, window=window, use_c=True, include_distance=True)
        ref_dist = dtw_ndim.distance(a, b, window=window, use_c=True)
        res = dtw_path(a, b, band=band)
        assert res.distance == pytest.approx(ref_dist, rel=1e-12)
        assert dtw_distance(a, b, band=band) == pytest.approx(ref_dist, rel=1e-12)
        np.testing.assert_array_equal(res.path, np.asarray(ref_path))


def test_one_channel_and_long_sequences() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=1200), rng.normal(size=1100)
    ref = dtw_ndim.distance(a[:, None], b[:, None], use_c=True)
    assert dtw_path(a, b).distance == pytest.approx(ref, rel=1e-12)


def test_bad_inputs_raise_clear_errors() -> None:
    a = np.zeros((5, 3))
    with pytest.raises(InvalidDemonstration, match="same"):
        dtw_path(a, np.zeros((5, 2)))
    bad = a.copy()
    bad[2, 1] = np.nan
    with pytest.raises(InvalidDemonstration, match="NaN"):
        dtw_distance(bad, a)
    with pytest.raises(InvalidDemonstration, match=r"\(n, d\)"):
        dtw_path(np.zeros((0, 3)), a)
    with pytest.raises(InvalidConfig, match="band"):
        dtw_path(a, a, band=-1)
