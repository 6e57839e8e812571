"""``lfd-studio execute``: run a learned model in the cell with admittance control.

The reference first goes through the 3-D force-field dry run; an unsafe one is
refused (exit 2, with the reason) unless ``--force-unsafe``. Prints the run's
summary (outcome, peak and average force, classification, events), or with
``--json`` one object: ``{"outcome", "dry_run": {...}, "summary": {...}}``.
"""

from __future__ import annotations

import argparse
import json
import sys

from app.model_io import load_model
from sim import Cell, Disturbance, InvalidParameter, UnsafeReference
from sim.execution import ExecutionConfig, Executor
from sim.forcefield import ForceField
from sim.reference import Reference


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
    model = load_model(args.model)
    cell = Cell()
    reference = Reference.from_model(model, dt=cell.config.timestep)
    dry = ForceField(cell, reference).dry_run()
    if not dry.safe and not args.force_unsafe:
        raise UnsafeReference(
            "the dry run refused the reference: "
            + "; ".join(dry.reasons)
            + " (pass --force-unsafe to execute anyway)"
        )
    config = ExecutionConfig(use_admittance=not args.no_admittance)
    result = Executor(cell, reference, config).run(disturbance)
    out = {"outcome": result.outcome, "dry_run": dry.summary(), "summary": result.summary}
    if args.json:
        print(json.dumps(out))
    else:
        s = result.summary
        print(f"outcome: {result.outcome}  ({s['controller']}, disturbance {s['disturbance']})")
        print(f"  peak |F| {s['peak_force_n']:.2f} N, average F {s['avg_force_n']}")
        depth_mm = float(s["final_depth_m"]) * 1e3  # type: ignore[arg-type]
        print(
            f"  classification {s['classification']}, final depth {depth_mm:.2f} mm, "
            f"latch {s['latch']}"
        )
        for e in s["events"]:  # type: ignore[union-attr]
            print(f"  t={e['t']:7.3f} s  {e['kind']:<14} {e['reason']}", file=sys.stdout)
    return 0 if result.outcome == "success" else 1
