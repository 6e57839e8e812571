"""``lfd-studio demo synth``: synthesise scripted human-like demonstrations to files.

Writes ``demo_000.npz``, ``demo_001.npz``, ... (one
:class:`~sim.demonstration.Demonstration` each, seeds ``seed, seed + 1, ...``)
and ``index.json`` (the files with their metadata) into ``--out``. Prints a
human summary with progress on stderr, or with ``--json`` one JSON object:
``{"out", "count", "seed", "rate", "all_success", "wall_s", "demonstrations":
[{"file", "seed", "duration_s", "samples", "success", "complete",
"peak_force_n"}, ...]}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from sim import Cell, InvalidParameter
from sim.demonstrator import synthesize
from sim.recorder import check_rate

#: Allowed number of demonstrations per call.
COUNT_RANGE = (1, 100)


def _check(args: argparse.Namespace) -> tuple[int, int, float, Path]:
    lo, hi = COUNT_RANGE
    if not lo <= args.count <= hi:
        raise InvalidParameter(f"--count must be within [{lo}, {hi}], got {args.count}")
    if not -(2**31) <= args.seed <= 2**31 - 1:
        raise InvalidParameter(f"--seed must be a 32-bit integer, got {args.seed}")
    rate = check_rate(args.rate)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InvalidParameter(f"--out must be a folder, but {out} is a file")
    return int(args.count), int(args.seed), rate, out


def main(args: argparse.Namespace) -> int:
    count, seed, rate, out = _check(args)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cell = Cell()
    rows, index = [], []
    for i in range(count):
        demo = synthesize(cell, seed + i, rate)
        name = f"demo_{i:03d}.npz"
        demo.save(out / name)
        index.append({"file": name, **demo.metadata()})
        rows.append(
            {
                "file": name,
                "seed": seed + i,
                "duration_s": round(demo.duration, 3),
                "samples": demo.samples,
                "success": demo.success,
                "complete": demo.complete,
                "peak_force_n": round(demo.peak_force, 3),
            }
        )
        if not args.json:
            print(
                f"[{i + 1}/{count}] {name}: seed {seed + i}, {demo.duration:.2f} s, "
                f"{'success' if demo.success else 'FAILED'}",
                file=sys.stderr,
                flush=True,
            )
    (out / "index.json").write_text(
        json.dumps({"count": count, "seed": seed, "rate": rate, "demonstrations": index}, indent=2)
    )
    wall = time.perf_counter() - t0
    ok = all(r["success"] for r in rows)
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(out),
                    "count": count,
                    "seed": seed,
                    "rate": rate,
                    "all_success": ok,
                    "wall_s": round(wall, 3),
                    "demonstrations": rows,
                }
            )
        )
    else:
        print(f"{count} demonstration(s) at {rate:g} Hz in {out} ({wall:.1f} s):")
        for r in rows:
            print(
                f"  {r['file']}  seed {r['seed']:>4}  {r['duration_s']:6.2f} s  "
                f"{r['samples']:>5} samples  peak {r['peak_force_n']:5.1f} N  "
                f"{'success' if r['success'] else 'FAILED'}"
            )
    return 0 if ok else 1
