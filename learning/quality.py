"""Quality report of a learned reference (a JSON-serialisable dict).

* **Fit**: RMS distance of the reference (GMR mean at the reference's
  samples) from each aligned demonstration, position [m] and force [N].
* **Smoothness**: RMS jerk [m/s³] of the reference and of every raw
  demonstration. All are first resampled (linear interpolation) on one
  uniform grid whose step is the coarsest median sample interval of the
  demonstrations, so a 1 kHz reference and a 50 Hz recording are compared at
  the same rate; jerk is the third finite difference divided by ``dt³``.
* **Outliers**: each demonstration's DTW distance to the reference, raw
  and per sample (``sqrt(D / (n + m))``, comparable across lengths and
  rates); a demonstration is flagged when its per-sample distance exceeds
  ``median + 3 * max(1.4826 * MAD, 0.1 * median)`` of the other
  demonstrations' distances (MAD scaled to a standard deviation for normal
  data, floored at 10 % of the median so a very tight group does not flag
  ordinary variation).
* **Phases**: per-phase durations per demonstration [s].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["outlier_flags", "quality_report", "rms_jerk"]

FloatArray = NDArray[np.float64]

#: Outlier rule ``median + OUTLIER_MADS * max(1.4826 * MAD, OUTLIER_FLOOR * median)``.
OUTLIER_MADS = 3.0
OUTLIER_FLOOR = 0.1


def _rms_norm(x: FloatArray) -> float:
    """RMS over rows of the Euclidean norm of each (n, c) row."""
    return math.sqrt(float(np.square(x).sum(axis=1).mean()))


def rms_jerk(t: FloatArray, position: FloatArray, dt: float) -> float:
    """RMS jerk magnitude [m/s³] of (n, 3) ``position`` [m] at times (n,) ``t`` [s],
    resampled with step ``dt`` [s]; 0 for fewer than 4 grid points."""
    grid = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    grid = grid[grid <= t[-1]]
    if grid.shape[0] < 4:
        return 0.0
    x = np.column_stack([np.interp(grid, t, position[:, c]) for c in range(position.shape[1])])
    jerk = np.diff(x, n=3, axis=0) / dt**3
    return _rms_norm(jerk)


def outlier_flags(distances: FloatArray, reference: int) -> tuple[list[bool], float]:
    """Flag demonstrations whose DTW distance to the reference is unusually large.

    Args:
        distances: (D,) DTW distances to the reference (0 for the reference).
        reference: index of the reference (never flagged, left out of the statistics).

    Returns:
        flags: D booleans; threshold: the distance above which a demo is flagged.
    """
    others = np.delete(distances, reference)
    med = float(np.median(others))
    mad = float(np.median(np.abs(others - med)))
    threshold = med + OUTLIER_MADS * max(1.4826 * mad, OUTLIER_FLOOR * med)
    flags = [bool(d > threshold) and k != reference for k, d in enumerate(distances)]
    return flags, threshold


def quality_report(
    *,
    reference: int,
    ref_position: FloatArray,
    ref_force: FloatArray,
    aligned_position: Sequence[FloatArray],
    aligned_force: Sequence[FloatArray],
    model_t: FloatArray,
    model_position: FloatArray,
    demo_times: Sequence[FloatArray],
    demo_positions: Sequence[FloatArray],
    distances: FloatArray,
    normalised: FloatArray,
    durations: FloatArray,
    relabelled: float,
    cells: int,
    cells_whole: int,
) -> dict[str, Any]:
    """Assemble the report.

    Args:
        reference: reference demonstration index.
        ref_position, ref_force: (n_ref, 3) GMR mean at the reference's samples [m], [N].
        aligned_position, aligned_force: per demonstration (n_ref, 3) [m], [N].
        model_t, model_position: (m,) [s] and (m, 3) [m], the reference at the control rate.
        demo_times, demo_positions: raw demonstrations, (n_d,) [s] and (n_d, 3) [m].
        distances: (D,) DTW distances to the reference (normalised channel units).
        normalised: (D,) the same per sample (outliers are judged on these).
        durations: (D, K) phase durations [s].
        relabelled: fraction of K-means labels changed for contiguous phases.
        cells, cells_whole: DP cells filled, and what whole-sequence DTW of the
            same pairs would have filled.
    """
    pos_err = [_rms_norm(ref_position - a) for a in aligned_position]
    force_err = [_rms_norm(ref_force - a) for a in aligned_force]
    dt = max(float(np.median(np.diff(t))) for t in demo_times)
    jerk_ref = rms_jerk(model_t, model_position, dt)
    jerk_demos = [rms_jerk(t, p, dt) for t, p in zip(demo_times, demo_positions, strict=True)]
    flags, threshold = outlier_flags(normalised, reference)
    return {
        "reference": int(reference),
        "rms_position_error_m": pos_err,
        "rms_force_error_n": force_err,
        "mean_rms_position_error_m": float(np.mean(pos_err)),
        "mean_rms_force_error_n": float(np.mean(force_err)),
        "jerk_grid_dt_s": dt,
        "rms_jerk_reference": jerk_ref,
        "rms_jerk_demos": jerk_demos,
        "reference_smoother_than_all": bool(all(jerk_ref < j for j in jerk_demos)),
        "dtw_distances": [float(d) for d in distances],
        "dtw_per_sample": [float(d) for d in normalised],
        "outlier_threshold": float(threshold),
        "outliers": flags,
        "outlier_indices": [k for k, f in enumerate(flags) if f],
        "phase_durations_s": durations.tolist(),
        "relabelled_fraction": float(relabelled),
        "dp_cells": int(cells),
        "dp_cells_whole_sequence": int(cells_whole),
    }
