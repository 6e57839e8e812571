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

With ``frames`` (one situation name -> :class:`~learning.frames.Frame` per
demonstration) the model is task-parameterised: segmentation and DTW run on
the demonstrations seen from the alignment frame (the jack), so demos taught
at different jack poses align on the same phases; the warping is applied to
every frame's view; a TP-GMM (:mod:`learning.tp`) is fitted over all views;
the stored reference is the product at the reference demonstration's frames.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from learning.align import Alignment, align, warp_to_reference
from learning.config import LearnConfig
from learning.data import ChannelScaler, Trajectory, as_trajectories, assembly_task
from learning.errors import InvalidConfig, InvalidFrame
from learning.frames import Situation
from learning.gmr import GaussianMixture, fit_gmm
from learning.model import LearnedModel, predict_gmm
from learning.quality import quality_report
from learning.segment import segment_phases
from learning.tp import TaskGMM, fit_tp_gmm
from learning.tp_learn import TaskFrames, checked_frames, local_orientation, local_signals
from learning.tp_model import TaskParameters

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


def _mean_orientation(
    quats: list[FloatArray] | None, al: Alignment, n_ref: int
) -> FloatArray | None:
    """(n_ref, 4) unit mean of the warped quaternions (each sign-matched to the reference)."""
    if quats is None:
        return None
    ref_q = quats[al.reference]
    acc = np.zeros((n_ref, 4))
    for q, path in zip(quats, al.paths, strict=True):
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


def _gmm_rows(
    t_ref: FloatArray, views: FloatArray, cfg: LearnConfig, init: str, label_view: int = 0
) -> tuple[FloatArray, NDArray[np.int64] | None]:
    """(P, D * n_ref, 7) ``[t, x, y, z, Fx, Fy, Fz]`` rows of P views (P, D, n_ref, 6)
    of the aligned samples (strided to ``gmm_max_samples``), and their initial labels
    (``init`` "path": path-length runs of view ``label_view``; "time": equal-time
    runs) or None (k-means)."""
    data = np.stack([np.concatenate([np.column_stack([t_ref, a]) for a in v]) for v in views])
    labels: NDArray[np.int64] | None = None
    n_ref, k = t_ref.shape[0], cfg.components
    if init == "path" and n_ref >= k:
        labels = np.tile(_path_labels(views[label_view], k), views.shape[1])
    elif init == "time" and n_ref >= k:
        labels = np.tile(np.arange(n_ref, dtype=np.int64) * k // n_ref, views.shape[1])
    if cfg.gmm_max_samples is not None and data.shape[1] > cfg.gmm_max_samples:
        stride = -(-data.shape[1] // cfg.gmm_max_samples)  # uniform stride
        data = data[:, ::stride]
        labels = None if labels is None else labels[::stride]
        if labels is not None and np.unique(labels).shape[0] < cfg.components:
            labels = None
    return data, labels


def _fit(t_ref: FloatArray, aligned: FloatArray, cfg: LearnConfig) -> GaussianMixture:
    """GMM over (D * n_ref, 7) ``[t, x, y, z, Fx, Fy, Fz]`` aligned samples."""
    data, labels = _gmm_rows(t_ref, aligned[None], cfg, cfg.gmm_init)
    return fit_gmm(
        data[0],
        components=cfg.components,
        reg_covar=cfg.reg_covar,
        seed=cfg.seed,
        max_iter=cfg.max_iter,
        init_labels=labels,
    )


def _fit_task(t_ref: FloatArray, views: FloatArray, cfg: LearnConfig, align: int) -> TaskGMM:
    """TP-GMM over P views (P, D, n_ref, 6), initial labels from view ``align``."""
    init = cfg.tp_gmm_init if views.shape[0] > 1 else cfg.gmm_init  # 1 frame: the plain GMM
    data, labels = _gmm_rows(t_ref, views, cfg, init, label_view=align)
    return fit_tp_gmm(
        data,
        components=cfg.components,
        reg_covar=cfg.reg_covar,
        seed=cfg.seed,
        max_iter=cfg.max_iter,
        init_labels=labels,
    )


def _carried(
    quats: list[FloatArray] | None,
    torques: list[FloatArray] | None,
    al: Alignment,
    t_ref: FloatArray,
    t_out: FloatArray,
) -> tuple[FloatArray | None, FloatArray | None]:
    """Mean orientation (m, 4) and torque (m, 3) at ``t_out`` (None where not given)."""
    n_ref = t_ref.shape[0]
    orientation = _mean_orientation(quats, al, n_ref)
    if orientation is not None:
        orientation = _resample(t_ref, orientation, t_out)
        orientation /= np.linalg.norm(orientation, axis=1, keepdims=True)
    torque = None
    if torques is not None:
        warped = [warp_to_reference(p, q, n_ref) for p, q in zip(al.paths, torques, strict=True)]
        torque = _resample(t_ref, np.mean(warped, axis=0), t_out)
    return orientation, torque


def _all_or_none(values: list[FloatArray | None]) -> list[FloatArray] | None:
    out = [v for v in values if v is not None]
    return out if len(out) == len(values) else None


def _task_stage(
    t_ref: FloatArray, raw: list[FloatArray], al: Alignment, task: TaskFrames, cfg: LearnConfig
) -> tuple[TaskGMM, FloatArray]:
    """TP-GMM and the aligned views (P, D, n_ref, 6) of every frame."""
    n_ref = t_ref.shape[0]
    views = np.stack(
        [
            [
                warp_to_reference(p, local_signals(s, fs[j]), n_ref)
                for p, s, fs in zip(al.paths, raw, task.per_demo, strict=True)
            ]
            for j in range(len(task.names))
        ]
    )
    return _fit_task(t_ref, views, cfg, task.align_index), views


def _task_params(
    trajs: list[Trajectory],
    al: Alignment,
    task: TaskFrames,
    tgmm: TaskGMM,
    t_ref: FloatArray,
    t_out: FloatArray,
) -> TaskParameters:
    """Frames, TP-GMM and orientation/torque relative to the alignment frame."""
    af = [fs[task.align_index] for fs in task.per_demo]
    quats = _all_or_none([tr.orientation for tr in trajs])
    torques = _all_or_none([tr.torque for tr in trajs])
    q_local, tau_local = _carried(
        None
        if quats is None
        else [local_orientation(q, f) for q, f in zip(quats, af, strict=True)],
        None
        if torques is None
        else [f.rotate_to_local(m) for m, f in zip(torques, af, strict=True)],
        al,
        t_ref,
        t_out,
    )
    return TaskParameters(
        names=task.names,
        align=task.align,
        gmm=tgmm,
        taught_rotations=task.rotations(),
        taught_origins=task.origins(),
        situation=tuple(task.per_demo[al.reference]),
        orientation=q_local,
        torque=tau_local,
    )


def learn(
    demos: Sequence[Any],
    *,
    config: LearnConfig | None = None,
    progress: Progress | None = None,
    frames: Sequence[Situation] | None = None,
    align_frame: str | None = None,
) -> LearnedModel:
    """Learn a reference trajectory and expected force from demonstrations.

    Args:
        demos: at least 2 objects with ``t`` (n,) [s], ``position`` (n, 3) [m],
            ``force`` (n, 3) [N], optionally ``orientation`` (n, 4) wxyz and
            ``torque`` (n, 3) [N m]; lengths and rates may differ.
        config: parameters (defaults: the paper's 10 clusters, 12 components).
        progress: called as ``progress(stage, fraction)`` with stage in
            "segmentation", "dtw", "gmm", "gmr" and fraction in [0, 1].
        frames: None for a plain model; else one situation per demonstration
            (a mapping name -> :class:`~learning.frames.Frame`, the same names
            in each) for a task-parameterised model (see :meth:`LearnedModel.at`).
        align_frame: the frame the demonstrations are aligned in; None for
            "jack" when there is such a frame, else the last one.

    Raises:
        NotEnoughDemonstrations, InvalidDemonstration, NotEnoughSamples,
        InvalidConfig, InvalidFrame: see :mod:`learning.errors`.
    """
    cfg = config or LearnConfig()
    assembly = assembly_task(demos)
    trajs = as_trajectories(demos)
    if cfg.reference is not None and cfg.reference >= len(trajs):
        raise InvalidConfig(
            f"reference must be an index in 0..{len(trajs) - 1} or None, got {cfg.reference}"
        )
    if frames is None and align_frame is not None:
        raise InvalidFrame(f"align_frame={align_frame!r} needs frames=...; got no frames")
    task = None if frames is None else checked_frames(frames, len(trajs), align_frame)
    clock = _Clock(progress)

    clock.report("segmentation", 0.0)
    raw = [tr.signals() for tr in trajs]
    seen = raw  # what segmentation and DTW see: base frame, or the alignment frame's view
    if task is not None:
        a = task.align_index
        seen = [local_signals(s, fs[a]) for s, fs in zip(raw, task.per_demo, strict=True)]
    scaler = ChannelScaler.fit(seen)
    z = [scaler.transform(s) for s in seen]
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
    if task is None:
        gmm, views, tgmm = _fit(t_ref, aligned, cfg), aligned[None], None
    else:
        tgmm, views = _task_stage(t_ref, raw, al, task, cfg)
        gmm = tgmm.in_base(task.per_demo[al.reference])
    clock.done("gmm")

    clock.report("gmr", 0.0)
    t_out = np.arange(int(np.floor(t_ref[-1] * cfg.control_rate + 1e-9)) + 1) / cfg.control_rate
    out = predict_gmm(gmm, t_out)
    at_ref = predict_gmm(gmm, t_ref)
    params = None
    if task is None or tgmm is None:
        orientation, torque = _carried(
            _all_or_none([tr.orientation for tr in trajs]),
            _all_or_none([tr.torque for tr in trajs]),
            al,
            t_ref,
            t_out,
        )
        ref_pos, ref_force, model_pos = at_ref.position, at_ref.force, out.position
        demo_pos = [tr.position for tr in trajs]
        view = aligned
    else:  # the quality report sees everything from the alignment frame
        params = _task_params(trajs, al, task, tgmm, t_ref, t_out)
        orientation, torque = params.carried(params.situation)
        ref_frame = task.per_demo[al.reference][task.align_index]
        ref_pos, model_pos = ref_frame.to_local(at_ref.position), ref_frame.to_local(out.position)
        ref_force = ref_frame.rotate_to_local(at_ref.force)
        demo_pos = [
            fs[task.align_index].to_local(tr.position)
            for tr, fs in zip(trajs, task.per_demo, strict=True)
        ]
        view = views[task.align_index]
    quality = quality_report(
        reference=al.reference,
        ref_position=ref_pos,
        ref_force=ref_force,
        aligned_position=list(view[:, :, :3]),
        aligned_force=list(view[:, :, 3:]),
        model_t=t_out,
        model_position=model_pos,
        demo_times=times,
        demo_positions=demo_pos,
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
        task=params,
        assembly_task=assembly,
    )
