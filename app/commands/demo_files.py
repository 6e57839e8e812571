"""``lfd-studio demo export`` and ``lfd-studio demo import``: demonstrations as datasets.

``demo export --demos DIR --format lerobot|robomimic|csv|npz --out OUT [--fps N]``
reads the ``*.npz`` of ``DIR`` (as ``demo synth`` writes them) and writes a
LeRobot v3.0 dataset folder, a robomimic HDF5 file, a folder of CSV files or
a ``demo synth`` folder at ``OUT``. ``demo import SRC --format
lerobot|robomimic --out DIR`` writes the demonstrations of a dataset as
``DIR/demo_000.npz``, ... and ``index.json``, a folder ``lfd-studio learn
--demos`` reads. ``OUT`` / ``DIR`` must be new (or an empty folder); nothing
is written when the input is refused (exit 2 and one line naming what is
wrong). Prints a human line, or with ``--json`` one object: ``{"format",
"out", "episodes", "frames", "wall_s", ...}`` (export to lerobot adds ``fps``
and ``resampled``, robomimic ``train`` and ``valid``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from app.services import datasets


def main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    if args.demo_command == "export":
        demos = datasets.load_folder(Path(args.demos))
        summary = datasets.export_to(demos, args.format, Path(args.out), fps=args.fps)
        verb = f"exported {summary['episodes']} demonstration(s) as {args.format}"
    else:
        demos = datasets.read_from(Path(args.src), args.format)
        summary = {
            "format": args.format,
            "out": args.out,
            **datasets.write_demo_folder(demos, Path(args.out)),
        }
        verb = f"imported {summary['episodes']} demonstration(s) from {args.format}"
    summary["wall_s"] = round(time.perf_counter() - t0, 3)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{verb}: {summary['frames']} frames in {summary['out']} ({summary['wall_s']} s)")
    return 0
