"""``lfd-studio sweep``: map where a learned model holds and where it breaks.

One headless execution of ``--model`` per case of the design: ``--grid
NAME=SPEC`` (every combination; SPEC is ``a,b,c`` or ``lo:hi:num``) or
``--random NAME=SPEC --samples N`` (seeded draws; SPEC is ``lo:hi`` or
``a,b``), ``--fixed NAME=VALUE`` for axes that do not vary, or the whole
design as JSON with ``--design FILE``. Axes: see ``lfd-studio sweep --help``.
Backends: ``process`` (default: one worker process per core), ``serial``,
``ray`` (``--ray-address`` or ``$LFD_STUDIO_RAY_ADDRESS`` joins a cluster,
``auto`` as Ray defines it; without one a local Ray starts for the run).

Output: a progress bar on a terminal; ``--jsonl`` one JSON line per finished
case then a summary line; ``--json`` one final object ``{design, backend,
cases, wall_s, cases_per_s, outcomes, rows}``. ``--out DIR`` writes
``rows.csv``, ``results.json`` and the heatmaps ``sweep_outcome.png`` and
``sweep_fy.png`` over ``--heatmap X,Y`` (default: the first two axes).

The cells hold the model's task (``model.assembly_task``; ``--task NAME|FILE.toml``
overrides it, a user's task needs its file). Before any case runs, the dry run
checks the reference at every jack pose of the design (its ``jack_x_mm``,
``jack_y_mm``, ``jack_yaw_deg`` axes; a task-parameterised model moved to each);
one refusal refuses the sweep unless ``--force-unsafe``. RJ45 cases run on the
backend; another task's run in threads of this process (``serial``: one,
``process``: ``--workers``, default one per core; the report's ``backend`` says
``threads``), each thread with its own cell of the task.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from app.commands._progress import Progress
from sim.errors import InvalidParameter
from sim.experiments.sweep_axes import AXES, allowed_axes


def _value(name: str, text: str) -> Any:
    if name not in AXES:
        raise InvalidParameter(f"unknown axis {name!r}; allowed axes: {allowed_axes()}")
    kind = AXES[name].kind
    if kind == "choice":
        return text
    try:
        return int(text) if kind == "int" else float(text)
    except ValueError:
        raise InvalidParameter(f"{name}: {text!r} is not a number") from None


def _split(item: str, flag: str) -> tuple[str, str]:
    name, sep, spec = item.partition("=")
    if not sep or not name or not spec:
        raise InvalidParameter(f"{flag} takes NAME=SPEC, got {item!r}")
    return name.strip(), spec.strip()


def _grid_spec(name: str, spec: str) -> Any:
    parts = spec.split(":")
    if len(parts) == 3:
        try:
            num = int(parts[2])
        except ValueError:
            raise InvalidParameter(
                f"{name}: lo:hi:num needs an integer num, got {spec!r}"
            ) from None
        return {"min": _value(name, parts[0]), "max": _value(name, parts[1]), "num": num}
    if len(parts) != 1:
        raise InvalidParameter(f"--grid {name}= takes a,b,c or lo:hi:num, got {spec!r}")
    return [_value(name, v) for v in spec.split(",")]


def _random_spec(name: str, spec: str) -> Any:
    parts = spec.split(":")
    if len(parts) == 2:
        return {"min": _value(name, parts[0]), "max": _value(name, parts[1])}
    if len(parts) != 1:
        raise InvalidParameter(f"--random {name}= takes lo:hi or a,b, got {spec!r}")
    return [_value(name, v) for v in spec.split(",")]


def design_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The design dict the flags describe (validated later by ``SweepDesign``)."""
    if args.design is not None:
        if args.grid or args.random or args.fixed:
            raise InvalidParameter("give the design either as --design FILE or as flags")
        try:
            return json.loads(Path(args.design).read_text())
        except json.JSONDecodeError as exc:
            raise InvalidParameter(f"{args.design} is not JSON: {exc}") from exc
    design: dict[str, Any] = {"seed": args.seed, "start_s": args.start_s}
    if args.grid:
        design["grid"] = {n: _grid_spec(n, s) for n, s in (_split(g, "--grid") for g in args.grid)}
    if args.random:
        items = (_split(r, "--random") for r in args.random)
        design["random"] = {n: _random_spec(n, s) for n, s in items}
        design["samples"] = args.samples
    if args.fixed:
        items = (_split(f, "--fixed") for f in args.fixed)
        design["fixed"] = {n: _value(n, s) for n, s in items}
    return design


def _dry_runs(model: Any, task: Any, poses: list[Any], force_unsafe: bool) -> int:
    """The dry run at each jack pose of the design; the number of poses checked.

    Raises:
        UnsafeReference: it refused the reference at a pose (and not ``force_unsafe``).
    """
    from app.commands._task import cell_of
    from sim import UnsafeReference
    from sim.execution.executor import check_task
    from sim.execution.forcefield import ForceField
    from sim.experiments.generalise import reference_for_cell

    cell = cell_of(task)
    for pose in poses:
        if cell.fixture_pose != pose:
            cell.set_fixture_pose(pose)
        reference = reference_for_cell(model, cell)
        check_task(reference, cell)
        dry = ForceField(cell, reference).dry_run()
        if not dry.safe and not force_unsafe:
            at = ", ".join(f"{k} {v:g}" for k, v in pose.as_mm_deg().items())
            raise UnsafeReference(
                f"the dry run refused the reference with the jack at {at}: "
                + "; ".join(dry.reasons)
                + " (pass --force-unsafe to sweep it anyway)"
            )
    return len(poses)


def _task_rows(
    args: argparse.Namespace, model: Any, task: Any, cases: list[Any], on_row: Any
) -> list[dict[str, Any]]:
    """The cases in threads of this process, on cells of ``task``."""
    import os
    import threading

    from sim.experiments.generalise import reference_for_cell
    from sim.experiments.task_sweep import run_task_cases

    if args.backend == "ray":
        raise InvalidParameter(
            f"--backend ray sweeps RJ45 models; a {task.name} model sweeps on serial or process"
        )
    workers = 1 if args.backend == "serial" else args.workers or os.cpu_count() or 1
    refs: dict[Any, Any] = {}
    lock = threading.Lock()

    def reference_at(cell: Any) -> Any:
        p = cell.fixture_pose
        key = (p.x, p.y, p.yaw) if model.frame_names else None  # a plain one: one for all
        with lock:
            if key not in refs:
                refs[key] = reference_for_cell(model, cell)
            return refs[key]

    return run_task_cases(task, reference_at, cases, workers=workers, on_row=on_row)


def main(args: argparse.Namespace) -> int:
    from app.commands._task import model_task
    from app.model_io import load_model
    from app.runtime.sweep_backends import run_cases
    from app.runtime.sweep_run import SweepRun
    from app.runtime.worker_tasks import sweep_model
    from app.services import sweep_report
    from app.settings import read_ray_address
    from sim import BUILTIN_TASKS
    from sim.experiments.sweep import SweepDesign
    from sim.experiments.task_sweep import design_poses

    design = SweepDesign.from_dict(design_from_args(args))
    model = load_model(args.model)
    task = model_task(model, getattr(args, "task", None))
    on_backend = task == BUILTIN_TASKS["rj45"]  # the backends' workers hold RJ45 cells
    if args.backend == "ray" and on_backend:
        from app.runtime.sweep_ray import require

        require()
    cases = design.cases()
    checked = _dry_runs(model, task, design_poses(cases), args.force_unsafe)
    quiet = not sys.stderr.isatty() or args.json or args.jsonl
    bar = Progress(bool(quiet), total=len(design), unit="case")
    bar.start("cases")

    def on_row(row: dict[str, Any]) -> None:
        bar.advance("cases")
        if args.jsonl:
            print(json.dumps(row), flush=True)

    t0 = time.perf_counter()
    if on_backend:
        rows = run_cases(
            args.backend,
            SweepRun(
                model=sweep_model(model),
                cases=cases,
                on_row=lambda done: on_row(done.row),
                workers=args.workers,
                ray_address=args.ray_address or read_ray_address(),
            ),
        )
        backend = args.backend
    else:
        rows = _task_rows(args, model, task, cases, on_row)
        backend = "threads"
    bar.close()
    wall = time.perf_counter() - t0
    out: dict[str, Any] = {
        "design": design.as_dict(),
        "task": task.name,
        "dry_run_poses": checked,
        "backend": backend,
        "cases": len(rows),
        "wall_s": round(wall, 3),
        "cases_per_s": round(len(rows) / wall, 3),
        "outcomes": sweep_report.summary(rows),
    }
    if args.out is not None:
        out["files"] = _write(args, design, rows, out)
    if args.json:
        print(json.dumps({**out, "rows": rows}))
    elif args.jsonl:
        print(json.dumps(out))
    else:
        print(
            f"{len(rows)} {task.name} cases in {wall:.1f} s on {backend} "
            f"({out['cases_per_s']:.2f} cases/s): "
            + ", ".join(f"{k} {v}" for k, v in out["outcomes"].items())
        )
        for f in out.get("files", []):
            print(f"  wrote {f}")
    return 0


def _write(args: argparse.Namespace, design: Any, rows: list[dict[str, Any]], out: dict) -> list:
    from app.services import sweep_report

    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    params = [*design.axes, *design.fixed]
    (folder / "rows.csv").write_text(sweep_report.to_csv(rows, params))
    (folder / "results.json").write_text(json.dumps({**out, "rows": rows}, indent=1))
    files = [str(folder / "rows.csv"), str(folder / "results.json")]
    axes = list(design.axes)
    chosen = args.heatmap.split(",") if args.heatmap else axes[:2]
    if len(chosen) == 1:
        chosen = [chosen[0], ""]  # one axis: a single row
    x, y = (c.strip() for c in chosen[:2])
    for name in (x, y):
        if name and name not in params:
            raise InvalidParameter(f"--heatmap axis {name!r} is not in the design: {params}")
    return files + (sweep_report.write_figures(rows, x, y, folder) if rows else [])
