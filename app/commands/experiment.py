"""``lfd-studio experiment vibration|disturbance``: the paper's experiments.

``vibration`` learns from six scripted demonstrations (or takes ``--model``),
inserts under fixture vibration in Y at each frequency (``--freqs`` or
``--frequencies 0.25,0.5,1``) with admittance and with impedance only,
``--trials`` times each (default 4, seeded phases at onset), prints Table 1
(per frequency and controller, the mean over the trials of mean |FY|, signed
mean FY and the 95th percentile |FY| over the vibration window, with their
standard deviations, plus FX, FZ, peak |F|, success and stop) and the spread
across frequencies, and writes ``table1.csv``, ``figure6_forces.png``,
``figure7_trajectory.png``, ``figure_frequency_response.png`` (mean |FY|
against frequency for both controllers) and ``results.json`` into ``--out``.
``disturbance`` runs the labelled sweep and reports the classification accuracy.
Both take ``--task NAME|FILE.toml`` (default: the model's task, or RJ45 without
``--model``): the scripted demonstrations and every run's cell hold that task.
``generalise`` executes a task-parameterised and a plain model at new jack poses
(:mod:`app.commands.experiment_generalise`).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app.commands._progress import Progress
from app.commands._task import cell_of, model_task, task_from
from sim import Task
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.experiments.vibration import FIGURES, disturbance_sweep, vibration_experiment

_FIELDS = (
    "freq_hz",
    "controller",
    "trials",
    *(f"{k}{s}" for k in FIGURES for s in ("", "_std")),
    "success",
    "stopped",
    "classification",
)


def _reference(args: argparse.Namespace, quiet: bool) -> tuple[Reference, Task]:
    """The reference of ``--model`` (or of six scripted demonstrations of ``--task``)
    and the task its runs' cells hold; a model of another task is refused."""
    from app.model_io import load_model
    from sim.execution.executor import check_task

    ref = getattr(args, "task", None)
    if args.model is not None:
        model = load_model(args.model)
        task = model_task(model, ref)
        cell = cell_of(task)
    else:
        from learning import learn
        from sim.teaching.demonstrator import synthesize_many

        task = task_from(ref)
        cell = cell_of(task)
        if not quiet:
            print(
                f"learning from six scripted {task.name} demonstrations ...",
                file=sys.stderr,
                flush=True,
            )
        model = learn(synthesize_many(6, seed=0, cell=cell))
    reference = Reference.from_model(model, dt=cell.config.timestep)
    check_task(reference, cell)
    return reference, task


def _progress(quiet: bool, label: str) -> Callable[[float], None]:
    """A bar named ``label`` that the experiment's ``progress(fraction)`` moves (none
    when quiet); it closes when it reaches 100 %."""
    bars = Progress(quiet)

    def report(fraction: float) -> None:
        bars(label, fraction)
        if fraction >= 1.0:
            bars.close()

    return report


def _plots(results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    freqs = sorted({f for f, _ in results})
    fig, axes = plt.subplots(len(freqs), 3, figsize=(12, 2.6 * len(freqs)), squeeze=False)
    for r, f in enumerate(freqs):
        for c, name in enumerate(("Fx", "Fy", "Fz")):
            ax = axes[r][c]
            for ctrl, style in (("impedance", "--"), ("admittance", "-")):
                rec = results[(f, ctrl)].record
                ax.plot(rec.t, rec.force[:, c], style, lw=0.8, label=ctrl)
            rec = results[(f, "admittance")].record
            ax.plot(rec.t, rec.expected_force[:, c], ":", lw=0.8, color="k", label="expected")
            ax.set_title(f"{f:g} Hz: {name} [N]", fontsize=9)
            ax.set_xlabel("t [s]", fontsize=8)
        axes[r][0].legend(fontsize=7)
    fig.tight_layout()
    f6 = out / "figure6_forces.png"
    fig.savefig(f6, dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(len(freqs), 2, figsize=(10, 2.6 * len(freqs)), squeeze=False)
    for r, f in enumerate(freqs):
        rec = results[(f, "admittance")].record
        base = results[(f, "impedance")].record
        ax = axes[r][0]
        ax.plot(rec.t, rec.position[:, 1] * 1e3, label="TCP y (admittance)")
        ax.plot(base.t, base.position[:, 1] * 1e3, "--", label="TCP y (impedance)")
        ax.plot(
            rec.t,
            (rec.reference[:, 1] + rec.fixture) * 1e3,
            ":",
            color="k",
            label="reference + fixture",
        )
        ax.set_title(f"{f:g} Hz: Y [mm]", fontsize=9)
        ax.legend(fontsize=7)
        ax = axes[r][1]
        ax.plot(rec.t, rec.position[:, 2] * 1e3, label="TCP z")
        ax.plot(rec.t, rec.reference[:, 2] * 1e3, ":", color="k", label="reference z")
        ax.set_title(f"{f:g} Hz: Z [mm]", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    f7 = out / "figure7_trajectory.png"
    fig.savefig(f7, dpi=110)
    plt.close(fig)
    return [str(f6), str(f7)]


def _response_plot(rows: list[dict[str, Any]], out: Path) -> str:
    """Mean |FY| over the vibration window against frequency, both controllers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for ctrl, style in (("admittance", "o-"), ("impedance", "s--")):
        rs = sorted((r for r in rows if r["controller"] == ctrl), key=lambda r: r["freq_hz"])
        ax.errorbar(
            [r["freq_hz"] for r in rs],
            [r["avg_abs_fy"] for r in rs],
            yerr=[r["avg_abs_fy_std"] for r in rs],
            fmt=style,
            capsize=3,
            label=ctrl,
        )
    ax.set_xlabel("vibration frequency [Hz]")
    ax.set_ylabel("mean |FY| [N]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = out / "figure_frequency_response.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def _freqs(args: argparse.Namespace) -> list[float]:
    if args.frequencies is None:
        return list(args.freqs)
    try:
        freqs = [float(v) for v in args.frequencies.split(",") if v.strip()]
    except ValueError:
        raise InvalidParameter(
            f"--frequencies must be comma-separated numbers [Hz], got {args.frequencies!r}"
        ) from None
    if not freqs:
        raise InvalidParameter("--frequencies must name at least one frequency [Hz]")
    return freqs


def _vibration(args: argparse.Namespace) -> int:
    if not 0 < args.amplitude_mm <= 5:
        raise InvalidParameter(f"--amplitude-mm must be in (0, 5], got {args.amplitude_mm:g}")
    if not 1 <= args.trials <= 50:
        raise InvalidParameter(f"--trials must be within [1, 50], got {args.trials}")
    args.freqs = _freqs(args)
    for f in args.freqs:
        if not 0 < f <= 5:
            raise InvalidParameter(f"--freqs values must be in (0, 5] Hz, got {f:g}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    reference, task = _reference(args, args.json)
    exp = vibration_experiment(
        reference,
        task=task,
        freqs=args.freqs,
        amplitude=args.amplitude_mm * 1e-3,
        trials=args.trials,
        progress=_progress(args.json, "runs"),
    )
    rows = exp["rows"]
    with (out / "table1.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=_FIELDS)
        w.writeheader()
        for row in rows:  # type: ignore[union-attr]
            w.writerow({k: row[k] for k in _FIELDS})
    figures = _plots(exp["results"], out)  # type: ignore[arg-type]
    figures.append(_response_plot(rows, out))  # type: ignore[arg-type]
    summary = {
        "task": task.name,
        "rows": rows,
        "spread": exp["spread"],
        "trials": args.trials,
        "phases_rad": exp["phases"],
        "amplitude_mm": args.amplitude_mm,
        "table_csv": str(out / "table1.csv"),
        "figures": figures,
        "wall_s": round(time.perf_counter() - t0, 2),
    }
    (out / "results.json").write_text(json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"Table 1 ({task.name}): force over the vibration window, "
            f"{args.amplitude_mm:g} mm in Y, mean (std) of {args.trials} trials"
        )
        print(
            f"{'freq':>6} {'controller':>11} {'avg FX':>8} {'avg FZ':>8} {'mean|FY|':>15} "
            f"{'mean FY':>16} {'p95|FY|':>15} {'peak|F|':>8} {'success':>8} {'stopped':>8}"
        )
        for r in rows:  # type: ignore[union-attr]
            print(
                f"{r['freq_hz']:6.2f} {r['controller']:>11} {r['avg_fx']:8.4f} {r['avg_fz']:8.4f} "
                f"{r['avg_abs_fy']:7.4f} ({r['avg_abs_fy_std']:.4f}) "
                f"{r['avg_fy']:8.4f} ({r['avg_fy_std']:.4f}) "
                f"{r['p95_abs_fy']:7.4f} ({r['p95_abs_fy_std']:.4f}) {r['peak_f']:8.3f} "
                f"{r['success']!s:>8} {r['stopped']!s:>8}"
            )
        for ctrl, sp in exp["spread"].items():  # type: ignore[union-attr]
            text = ", ".join(f"{k} {v['relative']:.1%}" for k, v in sp.items())
            print(f"spread across frequencies ({ctrl}): {text}")
        print(f"wrote {out / 'table1.csv'}, {', '.join(figures)}")
    return 0


def _disturbance(args: argparse.Namespace) -> int:
    reference, task = _reference(args, args.json)
    sweep = disturbance_sweep(reference, progress=_progress(args.json, "cases"), task=task)
    if args.json:
        print(json.dumps(sweep))
    else:
        for c in sweep["cases"]:  # type: ignore[union-attr]
            mark = "ok " if c["correct"] else "BAD"
            print(
                f"{mark} {c['case']:<26} -> {c['classification']:<12} amp "
                f"{c['amplitude_estimate_mm']:.2f} mm  f {c['frequency_estimate_hz']:.2f} Hz  "
                f"{c['outcome']}"
            )
        print(f"classification accuracy: {float(sweep['accuracy']):.1%}")  # type: ignore[arg-type]
    return 0


def main(args: argparse.Namespace) -> int:
    if args.experiment_command == "vibration":
        return _vibration(args)
    if args.experiment_command == "generalise":
        from app.commands.experiment_generalise import main as generalise

        return generalise(args)
    if args.experiment_command == "tasks":
        from app.commands.experiment_tasks import main as tasks

        return tasks(args)
    return _disturbance(args)
