"""``lfd-studio run``: the headless main job until the studio server lands.

A scripted insertion in the cell from 1 mm lateral misalignment, its outcome
(depth, latch, peak force), then the ``bench sim`` figures.
"""

from __future__ import annotations

import argparse
import json

from app.commands import bench_sim
from sim import Cell, straight_insertion


def main(args: argparse.Namespace) -> int:
    cell = Cell()
    trace = straight_insertion(cell, offset=(0.001, 0.0))
    outcome = {
        "success": trace.success,
        "depth_mm": round(trace.final_depth * 1e3, 3),
        "latch": trace.latch_seen,
        "peak_force_n": round(trace.peak_force, 2),
        "sim_time_s": round(float(trace.t[-1]), 3),
    }
    figures = bench_sim.measure()
    if args.json:
        print(json.dumps({"insertion": outcome, "bench_sim": figures}))
    else:
        print("scripted insertion from 1 mm lateral misalignment:")
        for k, v in outcome.items():
            print(f"  {k:>14}: {v}")
        print("bench sim:")
        for k, v in figures.items():
            print(f"  {k:>18}: {v}")
    return 0 if trace.success else 1
