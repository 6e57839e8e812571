"""``lfd-studio learn``: SMMD-DTW + GMM/GMR reference from a folder of demonstrations.

Reads every ``*.npz`` in ``--demos`` (files written by ``demo synth``, one
:class:`~sim.teaching.demonstration.Demonstration` each; ``index.json`` is not
needed), skips recordings marked incomplete (interrupted), learns with
``--clusters`` phases and ``--components`` Gaussians, and writes the model to
``--out`` (:func:`app.model_io.save_model`). ``--task-frames auto|on|off`` is
REST's ``task_frames`` (:func:`app.services.models.task_frames`): "on" learns a
task-parameterised model over the demonstrations' frames (the jack's, and the
start's where it varies), "off" a plain one, "auto" (the default) a
task-parameterised one when the demonstrations were taught at more than one jack
pose. Prints a human summary, with stage progress on stderr, or with ``--json``
one JSON object::

    {"out", "n_demos", "skipped", "samples", "total_samples", "clusters",
     "task", "task_parameterised", "frames",
     "components", "reference", "model": {"samples", "duration_s",
     "control_rate_hz"}, "timings_s": {"load", "segmentation", "dtw", "gmm",
     "gmr", "save", "total"}, "quality": {...summary...}}
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from app.commands._progress import Progress
from app.model_io import save_model
from learning import LearnConfig, LearnedModel, NotEnoughDemonstrations, learn


def _load(folder: Path) -> tuple[list[Any], list[str], list[str]]:
    """Demonstrations in ``folder`` (sorted by name), their file names, skipped names."""
    from sim.teaching.demonstration import Demonstration

    if not folder.is_dir():
        raise FileNotFoundError(f"--demos folder {folder} does not exist")
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise NotEnoughDemonstrations(f"no demonstration .npz files in {folder}")
    demos, names, skipped = [], [], []
    for f in files:
        try:
            demo = Demonstration.load(f)
        except ValueError as exc:
            raise type(exc)(f"{f.name}: {exc}") from exc
        if getattr(demo, "complete", True):
            demos.append(demo)
            names.append(f.name)
        else:
            skipped.append(f.name)
    return demos, names, skipped


def _quality_summary(model: LearnedModel) -> dict[str, Any]:
    q = model.quality
    keys = (
        "mean_rms_position_error_m",
        "mean_rms_force_error_n",
        "rms_jerk_reference",
        "reference_smoother_than_all",
        "outlier_indices",
        "relabelled_fraction",
        "dp_cells",
        "dp_cells_whole_sequence",
    )
    out = {k: q[k] for k in keys}
    out["rms_jerk_demos_min"] = min(q["rms_jerk_demos"])
    out["dtw_per_sample"] = q["dtw_per_sample"]
    return out


def main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    demos, names, skipped = _load(Path(args.demos))
    t_load = time.perf_counter() - t0
    config = LearnConfig(clusters=args.clusters, components=args.components)
    from app.services.models import task_frames

    frames = task_frames(demos, getattr(args, "task_frames", "auto"))
    with Progress(bool(args.json)) as progress:  # a bar per stage
        model = learn(demos, config=config, progress=progress, frames=frames)
    t1 = time.perf_counter()
    out = save_model(model, args.out)
    t_save = time.perf_counter() - t1
    summary = {
        "out": str(out),
        "n_demos": len(demos),
        "files": names,
        "skipped": skipped,
        "samples": [int(d.t.shape[0]) for d in demos],
        "total_samples": int(sum(d.t.shape[0] for d in demos)),
        "clusters": config.clusters,
        "components": config.components,
        "task": model.assembly_task or "rj45",
        "task_parameterised": bool(model.frame_names),
        "frames": list(model.frame_names),
        "reference": model.reference,
        "model": {
            "samples": int(model.t.shape[0]),
            "duration_s": round(model.duration, 4),
            "control_rate_hz": config.control_rate,
        },
        "timings_s": {
            "load": round(t_load, 4),
            **{k: round(v, 4) for k, v in model.timings.items()},
            "save": round(t_save, 4),
            "total": round(time.perf_counter() - t0, 4),
        },
        "quality": _quality_summary(model),
    }
    if args.json:
        print(json.dumps(summary))
        return 0
    q = summary["quality"]
    print(
        f"learned from {len(demos)} demonstration(s) ({summary['total_samples']} samples"
        + (f", skipped incomplete {', '.join(skipped)}" if skipped else "")
        + f") -> {out}"
    )
    kind = (
        f"task-parameterised over {', '.join(model.frame_names)}" if model.frame_names else "plain"
    )
    print(f"  task {summary['task']}, {kind} model")
    print(
        f"  reference demo {model.reference} ({names[model.reference]}), "
        f"{config.clusters} phases, {config.components} Gaussians, "
        f"{summary['model']['samples']} samples at {config.control_rate:g} Hz "
        f"({model.duration:.2f} s)"
    )
    print(
        f"  fit: RMS {q['mean_rms_position_error_m'] * 1e3:.2f} mm, "
        f"{q['mean_rms_force_error_n']:.2f} N; jerk {q['rms_jerk_reference']:.3g} m/s³ "
        f"(demos >= {q['rms_jerk_demos_min']:.3g}); DP cells {q['dp_cells']:,} "
        f"(whole-sequence {q['dp_cells_whole_sequence']:,})"
    )
    if q["outlier_indices"]:
        print(f"  outliers: {', '.join(names[i] for i in q['outlier_indices'])}")
    timing = ", ".join(f"{k} {v:.2f} s" for k, v in summary["timings_s"].items())
    print(f"  time: {timing}")
    return 0
