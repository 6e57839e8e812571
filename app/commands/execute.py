"""``lfd-studio execute``: run a learned model in the cell with admittance control.

``--fixture-pose x_mm,y_mm,yaw_deg`` places the jack first (offsets from the
default pose, +-60 mm and +-30 deg); a task-parameterised model is moved to it
(:func:`sim.experiments.generalise.reference_for_cell`), a plain one runs as taught. The
reference first goes through the 3-D force-field dry run; an unsafe one is
refused (exit 2, with the reason) unless ``--force-unsafe``. ``--force-limit-n``,
``--amplitude-limit-mm`` and ``--amplitude-band-mm`` set the safety stop's limits
(:meth:`sim.evaluation.config.EvaluationConfig.with_limits`). Prints the run's
summary (outcome, peak and average force, classification, events), or with
``--json`` one object: ``{"outcome", "task", "fixture_pose": {"x_mm", "y_mm",
"yaw_deg"}, "dry_run": {...}, "summary": {...}}``.

The cell holds the task the model was taught on (``model.assembly_task``; a
model that names none is RJ45's); ``--task NAME|FILE.toml`` overrides it (a
model taught on a user's task needs its file). A model taught on another task
than the cell's is refused (exit 2), naming both.
"""

from __future__ import annotations

import argparse
import json
import sys

from app.commands._task import cell_of, model_task
from app.model_io import load_model
from sim import Disturbance, EvaluationConfig, InvalidParameter, UnsafeReference
from sim.execution.executor import ExecutionConfig, Executor, check_task
from sim.execution.forcefield import ForceField
from sim.experiments.generalise import reference_for_cell


def disturbance_from_args(
    vibration_hz: float | None, amplitude_mm: float | None, shift_mm: float | None
) -> Disturbance:
    """The disturbance named by the CLI flags (mm and Hz), validated."""
    vib = vibration_hz is not None or amplitude_mm is not None
    if vib and shift_mm is not None:
        raise InvalidParameter(
            "choose either --vibration-hz/--amplitude-mm or --shift-mm, not both"
        )
    if vib:
        if vibration_hz is None or amplitude_mm is None:
            raise InvalidParameter("a vibration needs both --vibration-hz and --amplitude-mm")
        return Disturbance(kind="vibration", frequency=vibration_hz, amplitude=amplitude_mm * 1e-3)
    if shift_mm is not None:
        return Disturbance(kind="shift", shift=shift_mm * 1e-3)
    return Disturbance()


def main(args: argparse.Namespace) -> int:
    disturbance = disturbance_from_args(args.vibration_hz, args.amplitude_mm, args.shift_mm)
    pose = None
    if getattr(args, "fixture_pose", None) is not None:
        from app.commands._poses import parse_poses

        poses = parse_poses(args.fixture_pose, "--fixture-pose")
        if len(poses) != 1:
            raise InvalidParameter('--fixture-pose takes one pose "x_mm,y_mm,yaw_deg"')
        pose = poses[0]
    model = load_model(args.model)
    cell = cell_of(model_task(model, getattr(args, "task", None)), pose)
    reference = reference_for_cell(model, cell)
    check_task(reference, cell)  # before the dry run, which would judge the wrong part
    dry = ForceField(cell, reference).dry_run()
    if not dry.safe and not args.force_unsafe:
        raise UnsafeReference(
            "the dry run refused the reference: "
            + "; ".join(dry.reasons)
            + " (pass --force-unsafe to execute anyway)"
        )
    evaluation = EvaluationConfig.with_limits(
        force_limit_n=args.force_limit_n,
        amplitude_limit_mm=args.amplitude_limit_mm,
        amplitude_band_mm=args.amplitude_band_mm,
    )
    config = ExecutionConfig(use_admittance=not args.no_admittance, evaluation=evaluation)
    result = Executor(cell, reference, config).run(disturbance)
    out = {
        "outcome": result.outcome,
        "task": cell.task.name,
        "fixture_pose": cell.fixture_pose.as_mm_deg(),
        "dry_run": dry.summary(),
        "summary": result.summary,
    }
    if args.json:
        print(json.dumps(out))
    else:
        s = result.summary
        fp = cell.fixture_pose
        print(
            f"outcome: {result.outcome}  ({cell.task.name}, {s['controller']}, "
            f"disturbance {s['disturbance']}, "
            f"jack at {fp.x_mm:g} mm, {fp.y_mm:g} mm, {fp.yaw_deg:g} deg)"
        )
        print(f"  peak |F| {s['peak_force_n']:.2f} N, average F {s['avg_force_n']}")
        depth_mm = float(s["final_depth_m"]) * 1e3  # type: ignore[arg-type]
        print(
            f"  classification {s['classification']}, final depth {depth_mm:.2f} mm, "
            f"latch {s['latch']}"
        )
        for e in s["events"]:  # type: ignore[union-attr]
            print(f"  t={e['t']:7.3f} s  {e['kind']:<14} {e['reason']}", file=sys.stdout)
    return 0 if result.outcome == "success" else 1
