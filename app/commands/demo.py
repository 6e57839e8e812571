"""``lfd-studio demo synth``: synthesise scripted human-like demonstrations to files.

Writes ``demo_000.npz``, ``demo_001.npz``, ... (one
:class:`~sim.teaching.demonstration.Demonstration` each, seeds ``seed, seed + 1, ...``)
and ``index.json`` (the files with their metadata) into ``--out``. Prints a
human summary with progress on stderr, or with ``--json`` one JSON object:
``{"out", "task", "count", "seed", "rate", "all_success", "wall_s", "demonstrations":
[{"file", "seed", "duration_s", "samples", "success", "complete",
"peak_force_n", "fixture_pose": {"x_mm", "y_mm", "yaw_deg"}}, ...]}``.

Jack poses (offsets from the default pose, x and y within +-60 mm, yaw within
+-30 deg), cycled over the demonstrations: ``--fixture-poses
"x_mm,y_mm,yaw_deg;..."``, or ``--random-poses N`` (N poses drawn with
``--seed`` within +-``--random-range-mm`` (30) and +-``--random-range-deg``
(15)). Without either, every demonstration is at the default pose.

``--task NAME|FILE.toml`` picks the assembly task (default RJ45); each
demonstration names it (``meta["task"]``), and so does ``index.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from app.commands._poses import parse_poses
from app.commands._progress import Progress
from app.commands._task import cell_of, task_from
from sim import InvalidParameter
from sim.cell.fixture import FixturePose, random_fixture_poses
from sim.teaching.demonstrator import synthesize
from sim.teaching.recorder import check_rate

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


def parse_fixture_poses(text: str) -> list[FixturePose]:
    """``"x_mm,y_mm,yaw_deg;..."`` as poses (offsets from the default pose), each in range."""
    return parse_poses(text, "--fixture-poses")


def _poses(args: argparse.Namespace) -> list[FixturePose] | None:
    """The jack poses to cycle over, or None for the default pose."""
    given = getattr(args, "fixture_poses", None)
    n_random = getattr(args, "random_poses", None)
    if given is not None and n_random is not None:
        raise InvalidParameter("give either --fixture-poses or --random-poses, not both")
    if given is not None:
        return parse_fixture_poses(given)
    if n_random is not None:
        try:
            return random_fixture_poses(
                n_random,
                args.seed,
                xy=float(getattr(args, "random_range_mm", 30.0)) / 1e3,
                yaw=math.radians(float(getattr(args, "random_range_deg", 15.0))),
            )
        except InvalidParameter as exc:
            raise InvalidParameter(f"--random-poses: {exc}") from None
    return None


def main(args: argparse.Namespace) -> int:
    count, seed, rate, out = _check(args)
    poses = _poses(args)
    task = task_from(getattr(args, "task", None))
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cell = cell_of(task)
    rows, index = [], []
    bars = Progress(bool(args.json), total=count, unit="demo")
    bars.start("demonstrations")
    for i in range(count):
        pose = None if poses is None else poses[i % len(poses)]
        demo = synthesize(cell, seed + i, rate, fixture_pose=pose)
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
                "fixture_pose": {k: round(v, 6) for k, v in demo.fixture_pose.as_mm_deg().items()},
            }
        )
        fp = demo.fixture_pose
        bars.write(
            f"{name}: seed {seed + i}, jack at ({fp.x_mm:g} mm, {fp.y_mm:g} mm, "
            f"{fp.yaw_deg:g} deg), {demo.duration:.2f} s, "
            f"{'success' if demo.success else 'FAILED'}"
        )
        bars.advance("demonstrations")
    bars.close()
    (out / "index.json").write_text(
        json.dumps(
            {
                "task": task.name,
                "count": count,
                "seed": seed,
                "rate": rate,
                "demonstrations": index,
            },
            indent=2,
        )
    )
    wall = time.perf_counter() - t0
    ok = all(r["success"] for r in rows)
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(out),
                    "task": task.name,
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
        print(f"{count} {task.name} demonstration(s) at {rate:g} Hz in {out} ({wall:.1f} s):")
        for r in rows:
            print(
                f"  {r['file']}  seed {r['seed']:>4}  {r['duration_s']:6.2f} s  "
                f"{r['samples']:>5} samples  peak {r['peak_force_n']:5.1f} N  "
                f"{'success' if r['success'] else 'FAILED'}"
            )
    return 0 if ok else 1
