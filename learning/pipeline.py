"""From demonstrations to a learned reference: ``learn(demos, config=...)``.

Stages (the names passed to ``progress``):

1. ``segmentation``: normalise channels (:class:`learning.data.ChannelScaler`),
   K-means phases shared by all demonstrations.
2. ``dtw``: SMMD-DTW of every demonstration against the reference (medoid
   unless configured), then each demonstration is warped onto the
   reference's samples.
3. ``gmm``: GMM over ``[t, x, y, z, Fx, Fy, Fz]`` of the aligned samples.
4. ``gmr``: GMR at the control rate: reference position, expected force
   and their covariances; the quality report.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from learning.align import Alignment, align, warp_to_reference
from learning.config import LearnConfig
from learning.data import ChannelScaler, Trajectory, as_trajectories
from learning.errors import InvalidConfig
from learning.gmr import GaussianMixture, fit_gmm
from learning.model import LearnedModel, predict_gmm
from learning.quality import quality_report
from learning.segment import segment_phases

__all__ = ["LearnConfig", "learn"]

FloatArray = NDArray[np.float64]
Progress = Callable[[str, float], None]


def _whole_cells(lengths: list[int], al: Alignment) -> int:
    """DP cells whole-sequence DTW would fill for the same pairs."""
    ref = al.reference
    cells = sum(lengths[ref] * n for d, n in enumerate(lengths) if d != ref)
    if al.pair_distances is not None:
        cells += sum(lengths[i] * lengths[j] for i in range(len(lengths)) for j in range(i))
    return cells


def _mean_orientation(trajs: list[Trajectory], al: Alignment, n_ref: int) -> FloatArray | None:
    """(n_ref, 4) unit mean of the warped quaternions (each sign-matched to the reference)."""
    if any(tr.orientation is None for tr in trajs):
        return None
    ref_q = trajs[al.reference].orientation
    assert ref_q is not None
    acc = np.zeros((n_ref, 4))
    for tr, path in zip(trajs, al.paths, strict=True):
        q = tr.orientation
        assert q is not None
        w = warp_to_reference(path, q, n_ref)
        acc += np.where(np.sum(w * ref_q, axis=1, keepdims=True) < 0, -w, w)
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.where(norm > 1e-12, acc / np.maximum(norm, 1e-12), ref_q)


def _resample(t_src: FloatArray, values: FloatArray, t_dst: FloatArray) -> FloatArray:
    return np.column_stack([np.interp(t_dst, t_src, values[:, c]) for c in range(values.shape[1])])


class _Clock:
    """Per-stage wall time and progress reports."""

    def __init__(self, progress: Progress | None) -> None:
        self.progress = progress
        self.timings: dict[str, float] = {}
        self._t0 = time.perf_counter()

    def report(self, stage: str, fraction: float) -> None:
        if self.progress is not None:
            self.progress(stage, float(min(max(fraction, 0.0), 1.0)))

    def done(self, stage: str) -> None:
        self.report(stage, 1.0)
        now = time.perf_counter()
        self.timings[stage] = now - self._t0
        self._t0 = now


def _path_labels(aligned: FloatArray, k: int) -> NDArray[np.int64]:
    """(n_ref,) component of each reference sample: k runs of equal path length.

    The path is the mean aligned position curve; 10 % of the mean step is added
    per sample so motionless phases still get their share.
    """
    mean = aligned[:, :, :3].mean(axis=0)
    step = np.r_[0.0, np.linalg.norm(np.diff(mean, axis=0), axis=1)]
    cum = np.cumsum(step + 0.1 * step.mean() + 1e-12)
    labels = np.minimum((k * (cum - cum[0]) / (cum[-1] - cum[0] + 1e-300)).astype(np.int64), k - 1)
    n = labels.shape[0]
    for i in range(n):  # every component non-empty: rise by at most 1, reach k-1 at the end
        low = k - (n - i)
        high = 0 if i == 0 else labels[i - 1] + 1
        labels[i] = min(max(labels[i], low), high)
    return labels


def _fit(t_ref: FloatArray, aligned: FloatArray, cfg: LearnConfig) -> GaussianMixture:
    """GMM over (D * n_ref, 7) ``[t, x, y, z, Fx, Fy, Fz]`` aligned samples."""
    data = np.concatenate([np.column_stack([t_ref, a]) for a in aligned])
    labels = None
    if cfg.gmm_init == "path" and t_ref.shape[0] >= cfg.components:
        labels = np.tile(_path_labels(aligned, cfg.components), aligned.shape[0])
    if cfg.gmm_max_samples is not None and data.shape[0] > cfg.gmm_max_samples:
        stride = -(-data.shape[0] // cfg.gmm_max_samples)  # uniform stride
        data = data[::stride]
        labels = None if labels is None else labels[::stride]
        if labels is not None and np.unique(labels).shape[0] < cfg.components:
            labels = None
    return fit_gmm(
        data,
        components=cfg.components,
        reg_covar=cfg.reg_covar,
        seed=cfg.seed,
        max_iter=cfg.max_iter,
        init_labels=labels,
    )


def _carried(
    trajs: list[Trajectory], al: Alignment, t_ref: FloatArray, t_out: FloatArray
) -> tuple[FloatArray | None, FloatArray | None]:
    """Mean orientation (m, 4) and torque (m, 3) at ``t_out``, when every demo has them."""
    n_ref = t_ref.shape[0]
    orientation = _mean_orientation(trajs, al, n_ref)
    if orientation is not None:
        orientation = _resample(t_ref, orientation, t_out)
        orientation /= np.linalg.norm(orientation, axis=1, keepdims=True)
    torque = None
    torques = [tr.torque for tr in trajs if tr.torque is not None]
    if len(torques) == len(trajs):
        warped = [warp_to_reference(p, q, n_ref) for p, q in zip(al.paths, torques, strict=True)]
        torque = _resample(t_ref, np.mean(warped, axis=0), t_out)
    return orientation, torque


def learn(
    demos: Sequence[Any],
    *,
    config: LearnConfig | None = None,
    progress: Progress | None = None,
) -> LearnedModel:
    """Learn a reference trajectory and expected force from demonstrations.

    Args:
        demos: at least 2 objects with ``t`` (n,) [s], ``position`` (n, 3) [m],
            ``force`` (n, 3) [N], optionally ``orientation`` (n, 4) wxyz and
            ``torque`` (n, 3) [N m]; lengths and rates may differ.
        config: parameters (defaults: the paper's 10 clusters, 12 components).
        progress: called as ``progress(stage, fraction)`` with stage in
            "segmentation", "dtw", "gmm", "gmr" and fraction in [0, 1].

    Raises:
        NotEnoughDemonstrations, InvalidDemonstration, NotEnoughSamples,
        InvalidConfig: see :mod:`learning.errors`.
    """
    cfg = config or LearnConfig()
    trajs = as_trajectories(demos)
    if cfg.reference is not None and cfg.reference >= len(trajs):
        raise InvalidConfig(
            f"reference must be an index in 0..{len(trajs) - 1} or None, got {cfg.reference}"
        )
    clock = _Clock(progress)

    clock.report("segmentation", 0.0)
    raw = [tr.signals() for tr in trajs]
    scaler = ChannelScaler.fit(raw)
    z = [scaler.transform(s) for s in raw]
    times = [tr.t for tr in trajs]
    seg = segment_phases(times, z, phases=cfg.clusters, time_weight=cfg.time_weight, seed=cfg.seed)
    clock.done("segmentation")

    clock.report("dtw", 0.0)
    bounds = seg.bounds if cfg.method == "smmd" else None
    al = align(
        z,
        bounds,
        reference=cfg.reference,
        band=cfg.band,
        workers=cfg.workers,
        progress=lambda f: clock.report("dtw", f),
    )
    n_ref = trajs[al.reference].samples
    t_ref = times[al.reference] - times[al.reference][0]
    aligned = np.stack([warp_to_reference(p, s, n_ref) for p, s in zip(al.paths, raw, strict=True)])
    clock.done("dtw")

    clock.report("gmm", 0.0)
    gmm = _fit(t_ref, aligned, cfg)
    clock.done("gmm")

    clock.report("gmr", 0.0)
    t_out = np.arange(int(np.floor(t_ref[-1] * cfg.control_rate + 1e-9)) + 1) / cfg.control_rate
    out = predict_gmm(gmm, t_out)
    at_ref = predict_gmm(gmm, t_ref)
    orientation, torque = _carried(trajs, al, t_ref, t_out)
    quality = quality_report(
        reference=al.reference,
        ref_position=at_ref.position,
        ref_force=at_ref.force,
        aligned_position=list(aligned[:, :, :3]),
        aligned_force=list(aligned[:, :, 3:]),
        model_t=t_out,
        model_position=out.position,
        demo_times=times,
        demo_positions=[tr.position for tr in trajs],
        distances=al.distances,
        normalised=al.normalised,
        durations=seg.durations,
        relabelled=seg.relabelled,
        cells=al.cells,
        cells_whole=_whole_cells([tr.samples for tr in trajs], al),
    )
    clock.done("gmr")
    return LearnedModel(
        t=t_out,
        position=out.position,
        position_cov=out.position_cov,
        force=out.force,
        force_cov=out.force_cov,
        orientation=orientation,
        torque=torque,
        gmm=gmm,
        config=cfg,
        reference=al.reference,
        aligned_t=t_ref,
        aligned_position=np.ascontiguousarray(aligned[:, :, :3]),
        aligned_force=np.ascontiguousarray(aligned[:, :, 3:]),
        phase_bounds=np.stack(seg.bounds),
        phase_times=np.stack(
            [np.append(t[b[:-1]], t[-1]) - t[0] for t, b in zip(times, seg.bounds, strict=True)]
        ),
        norm_centre=scaler.centre,
        norm_scale=scaler.scale,
        quality=quality,
        timings=clock.timings,
    )
