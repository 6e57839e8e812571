"""The RJ45 cell's outputs as numbers, to hold them unchanged across a change of the cell.

Usage (from the repository root)::

    .venv/bin/python scripts/rj45_baseline.py --out tests/data/rj45_baseline.json

Writes, for the six scripted demonstrations of seed 0 (the suite's and the studio's
default set): per demonstration its duration, final depth, latch and the sums of its
positions and forces; the learned model's means; the nominal run's and a 1 mm 1 Hz
vibration run's summary figures; Table 1 (one trial at 0.5, 1 and 1.5 Hz).
``tests/sim/test_rj45_unchanged.py`` computes the same and compares.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

RUN_FIGURES = (
    "outcome",
    "peak_force_n",
    "final_depth_m",
    "latch_s",
    "engaged_s",
    "amplitude_max_m",
    "classification",
)


def demo_figures(demos) -> list[dict[str, Any]]:
    return [
        {
            "duration_s": float(d.t[-1] - d.t[0]),
            "samples": int(d.t.shape[0]),
            "final_depth_m": float(d.depth[-1]),
            "latched": bool(d.latch[-1] > 0.5),
            "position_sum": float(np.sum(d.position)),
            "force_sum": float(np.sum(d.force)),
        }
        for d in demos
    ]


def model_figures(model) -> dict[str, float]:
    return {
        "position_sum": float(np.sum(model.position)),
        "position_cov_sum": float(np.sum(model.position_cov)),
        "force_sum": float(np.sum(model.force)),
        "samples": int(model.t.shape[0]),
    }


def run_figures(summary: dict[str, object]) -> dict[str, object]:
    return {k: summary.get(k) for k in RUN_FIGURES}


def baseline(demos, model, reference) -> dict[str, Any]:
    from sim import Cell, Disturbance
    from sim.execution.executor import Executor
    from sim.experiments.vibration import vibration_experiment

    ex = Executor(Cell(), reference)
    nominal = ex.run(Disturbance())
    vib = ex.run(Disturbance(kind="vibration", amplitude=0.001, frequency=1.0))
    table = vibration_experiment(reference, trials=1, workers=1)
    return {
        "demos": demo_figures(demos),
        "model": model_figures(model),
        "nominal": run_figures(nominal.summary),
        "vibration_1mm_1hz": run_figures(vib.summary),
        "table1": [
            {k: v for k, v in row.items() if isinstance(v, int | float | str)}
            for row in table["rows"]  # type: ignore[union-attr]
        ],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    from learning import learn
    from sim.control.reference import Reference
    from sim.teaching.demonstrator import synthesize_many

    demos = synthesize_many(6, seed=0)
    model = learn(demos)
    out = baseline(demos, model, Reference.from_model(model))
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({"wrote": str(args.out)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
