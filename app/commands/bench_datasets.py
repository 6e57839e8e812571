"""``lfd-studio bench datasets``: what exporting and importing demonstration datasets costs.

Figures (one JSON object), for 6 demonstrations and for ``--count`` (default 100):
    export_{n}_{fmt}_s: :func:`app.services.datasets.export_to` of ``n`` scripted
        demonstrations (seeds 0, 1, ...; 100 Hz) in ``fmt`` (lerobot, robomimic, csv,
        npz), the shortest of ``reps`` runs in this process (goal for n = 6: < 2 s).
    import_{n}_{fmt}_s: :func:`app.services.datasets.read_from` of that dataset
        (lerobot, robomimic): every demonstration read and checked.
    size_{n}_{fmt}_mb: the dataset on disk (a folder: its files together) [MB, 1e6 B].
    download_{n}_{fmt}_s, download_{n}_{fmt}_mb: the file ``GET /api/sessions/{id}/export``
        sends (lerobot: the folder zipped; robomimic: the HDF5 file), time and size;
        the page's "Import dataset" uploads it again (the upload limit: 64 MiB).
    upload_{n}_{fmt}_s: ``POST /api/sessions/{id}/import``'s work on that upload: read,
        checked and stored in one transaction (a new SQLite store, FULL sync).
    cli_export_6_{fmt}_s: ``lfd-studio demo export`` of the 6 as a fresh process, its
        imports included (lerobot, robomimic).
    frames_{n}: samples of the ``n`` demonstrations together.
    synthesis_s: wall time to synthesise them (not part of any other figure).

The datasets are written to a temporary folder, removed at the end.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from app import limits
from app.commands._report import print_figures
from app.services import datasets
from app.store import Store
from sim import Demonstration, InvalidParameter, synthesize_many

#: Goal from the issue: exporting 6 demonstrations, in each format.
GOAL_EXPORT_6_S = 2.0
#: ``synthesize_many`` makes at most this many at a time.
_BATCH = 100


def _size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def _best(fn: Callable[[int], Any], reps: int) -> float:
    """Shortest wall time of ``fn(k)`` over ``k = 0 .. reps - 1`` [s]."""
    best = float("inf")
    for k in range(reps):
        t0 = time.perf_counter()
        fn(k)
        best = min(best, time.perf_counter() - t0)
    return best


def _dest(work: Path, fmt: str, k: int) -> Path:
    return work / (f"{fmt}-{k}.hdf5" if fmt == "robomimic" else f"{fmt}-{k}")


def _set(demos: Sequence[Demonstration], work: Path, reps: int) -> dict[str, Any]:
    """The figures of one set of demonstrations (``n`` = its length)."""
    n = len(demos)
    work.mkdir()
    out: dict[str, Any] = {f"frames_{n}": sum(d.samples for d in demos)}
    for fmt in datasets.EXPORT_FORMATS:
        out[f"export_{n}_{fmt}_s"] = round(
            _best(lambda k, fmt=fmt: datasets.export_to(demos, fmt, _dest(work, fmt, k)), reps), 3
        )
        dest = _dest(work, fmt, 0)
        out[f"size_{n}_{fmt}_mb"] = round(_size(dest) / 1e6, 2)
        if fmt in datasets.IMPORT_FORMATS:
            out[f"import_{n}_{fmt}_s"] = round(_best(_reader(dest, fmt, n), reps), 3)
    out.update(_over_http(demos, work / "store"))
    return out


def _reader(src: Path, fmt: str, n: int) -> Callable[[int], None]:
    def read(_k: int) -> None:
        assert len(datasets.read_from(src, fmt)) == n

    return read


def _over_http(demos: Sequence[Demonstration], folder: Path) -> dict[str, Any]:
    """What the REST routes and the page's buttons do beyond the files: the download's
    bytes (:func:`app.services.datasets.export_bytes`, a zip for LeRobot) and the
    upload read back and stored in one transaction in a new store (SQLite, FULL sync)."""
    n = len(demos)
    out: dict[str, Any] = {}
    with Store.open(folder) as store:
        session = store.sessions.create("bench")
        for fmt in datasets.IMPORT_FORMATS:
            t0 = time.perf_counter()
            content, _, _ = datasets.export_bytes(demos, fmt, "dataset")
            out[f"download_{n}_{fmt}_s"] = round(time.perf_counter() - t0, 3)
            out[f"download_{n}_{fmt}_mb"] = round(len(content) / 1e6, 2)
            t0 = time.perf_counter()
            back = datasets.read_bytes(content, fmt)
            store.demonstrations.add_many(session, back, [None] * len(back))
            out[f"upload_{n}_{fmt}_s"] = round(time.perf_counter() - t0, 3)
    return out


def _cli(six: Path, work: Path) -> dict[str, float]:
    """``lfd-studio demo export`` of the folder ``six`` as fresh processes [s]."""
    out = {}
    for fmt in datasets.IMPORT_FORMATS:
        argv = [sys.executable, "-m", "app.cli", "demo", "export", "--demos", str(six)]
        argv += ["--format", fmt, "--out", str(_dest(work, f"cli-{fmt}", 0))]
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        out[f"cli_export_6_{fmt}_s"] = round(time.perf_counter() - t0, 3)
    return out


def synthesise(count: int) -> list[Demonstration]:
    """``count`` scripted demonstrations, seeds 0, 1, ..., at 100 Hz."""
    demos: list[Demonstration] = []
    for start in range(0, count, _BATCH):
        demos += synthesize_many(min(_BATCH, count - start), seed=start)
    return demos


def measure(count: int = 100, reps: int = 3) -> dict[str, Any]:
    if not 6 <= count <= 1000:
        raise InvalidParameter(f"--count must be within [6, 1000], got {count}")
    t0 = time.perf_counter()
    demos = synthesise(count)
    figures: dict[str, Any] = {"synthesis_s": round(time.perf_counter() - t0, 1)}
    with tempfile.TemporaryDirectory(prefix="lfd-bench-datasets-") as tmp:
        work = Path(tmp)
        datasets.export_to(demos[:2], "lerobot", work / "warm-up")  # imports, caches
        for n in sorted({6, count}):
            figures.update(_set(demos[:n], work / f"set-{n}", reps if n == 6 else 1))
        six = work / "six"
        datasets.write_demo_folder(demos[:6], six)
        figures.update(_cli(six, work))
    export_6 = [figures[f"export_6_{fmt}_s"] for fmt in datasets.EXPORT_FORMATS]
    figures["export_6_goal_s"] = GOAL_EXPORT_6_S
    figures["upload_limit_mb"] = round(limits.MAX_UPLOAD / 1e6, 2)
    figures["goals_met"] = bool(max(export_6) < GOAL_EXPORT_6_S)
    figures["count"] = count
    figures["cpu_count"] = os.cpu_count()
    return figures


def main(args: argparse.Namespace) -> int:
    print_figures(measure(args.count), as_json=args.json)
    return 0
